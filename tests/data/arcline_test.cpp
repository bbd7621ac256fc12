#include "covernet/data/nuscenes/arcline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <nlohmann/json.hpp>

#include "covernet/io/atomic_file.hpp"

namespace covernet::data::nuscenes {
namespace {

using nlohmann::json;
constexpr double kPi = std::numbers::pi;

ArclinePath path(double x, double y, double yaw, const std::string& shape, double radius,
                 std::array<double, 3> lengths) {
  ArclinePath p;
  p.start_pose = {{x, y}, yaw};
  p.shape = shape;
  p.radius_m = radius;
  p.segment_length_m = lengths;
  return p;
}

TEST(Arcline, StraightPathIsEvenlySpacedWithBothEnds) {
  // n = int(max(ceil(4 / 1) + 1.5, 2)) = 5 poses, 1 m apart, heading kept.
  const auto poses = discretize_arcline(path(0, 0, 0, "LSR", 10, {0, 4, 0}), 1.0);
  ASSERT_EQ(poses.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(poses[i].position.x, i, 1e-12);
    EXPECT_NEAR(poses[i].position.y, 0, 1e-12);
    EXPECT_NEAR(poses[i].yaw_rad, 0, 1e-12);
  }
  // 4.2 m at 1 m: ceil(4.2) + 1.5 = 6.5 -> 6 poses, spaced 4.2 / 5 = 0.84 m.
  const auto uneven = discretize_arcline(path(1, 1, kPi / 2, "LSR", 10, {0, 4.2, 0}), 1.0);
  ASSERT_EQ(uneven.size(), 6u);
  EXPECT_NEAR(uneven[1].position.y - uneven[0].position.y, 0.84, 1e-12);
  EXPECT_NEAR(uneven[5].position.y, 5.2, 1e-12);
  EXPECT_NEAR(uneven[5].position.x, 1.0, 1e-12);
}

TEST(Arcline, QuarterCircleLeftEndsAtTheCircle) {
  // A left arc of radius 2 from the origin facing east: centre (0, 2); after arc length
  // s the pose is (2 sin(s / 2), 2 (1 - cos(s / 2))), heading s / 2.
  const double quarter = kPi / 2 * 2.0;
  // At 1 m: int(ceil(pi) + 1.5) = 5 poses, pi / 4 m apart.
  const auto poses = discretize_arcline(path(0, 0, 0, "LSL", 2.0, {quarter, 0, 0}), 1.0);
  ASSERT_EQ(poses.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const double theta = k * kPi / 8;
    EXPECT_NEAR(poses[k].position.x, 2 * std::sin(theta), 1e-12) << k;
    EXPECT_NEAR(poses[k].position.y, 2 * (1 - std::cos(theta)), 1e-12) << k;
    EXPECT_NEAR(poses[k].yaw_rad, theta, 1e-12) << k;
  }
  // The same arc turning right mirrors it.
  const auto right = discretize_arcline(path(0, 0, 0, "RSR", 2.0, {quarter, 0, 0}), 1.0);
  EXPECT_NEAR(right[4].position.x, 2.0, 1e-12);
  EXPECT_NEAR(right[4].position.y, -2.0, 1e-12);
  EXPECT_NEAR(right[4].yaw_rad, -kPi / 2, 1e-12);
  // pose_at_length agrees at the midpoint and clamps beyond the end.
  const auto mid = arcline_pose_at_length(path(0, 0, 0, "LSL", 2.0, {quarter, 0, 0}), quarter / 2);
  EXPECT_NEAR(mid.position.x, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(mid.position.y, 2 - std::sqrt(2.0), 1e-12);
  const auto beyond = arcline_pose_at_length(path(0, 0, 0, "LSL", 2.0, {quarter, 0, 0}), 10.0);
  EXPECT_NEAR(beyond.position.y, 2.0, 1e-12);
}

TEST(Arcline, PrincipalValueIsHalfOpen) {
  EXPECT_NEAR(principal_value(kPi), -kPi, 1e-15);
  EXPECT_NEAR(principal_value(-kPi), -kPi, 1e-15);
  EXPECT_NEAR(principal_value(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(principal_value(0.25), 0.25, 1e-15);
}

TEST(Arcline, SegmentSignsFollowTheShape) {
  EXPECT_EQ(arcline_segment_signs("LSR"), (std::array<int, 3>{1, 0, -1}));
  EXPECT_EQ(arcline_segment_signs("RLR"), (std::array<int, 3>{-1, 1, -1}));
  EXPECT_EQ(arcline_segment_signs("LRL"), (std::array<int, 3>{1, -1, 1}));
  EXPECT_EQ(arcline_segment_signs("RSL"), (std::array<int, 3>{-1, 0, 1}));
}

void expect_poses(const std::vector<geometry::Pose2>& ours, const json& ref, const std::string& what) {
  ASSERT_EQ(ours.size(), ref.size()) << what;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_NEAR(ours[i].position.x, ref[i][0].get<double>(), 1e-9) << what << " " << i;
    EXPECT_NEAR(ours[i].position.y, ref[i][1].get<double>(), 1e-9) << what << " " << i;
    EXPECT_NEAR(ours[i].yaw_rad, ref[i][2].get<double>(), 1e-9) << what << " " << i;
  }
}

TEST(Arcline, EqualsTheDevkitOnStraightAndCurvedPaths) {
  const json ref = json::parse(io::read_file(COVERNET_SOURCE_DIR "/tests/data/fixtures/arcline_reference.json"));
  ASSERT_GE(ref.at("arclines").size(), 15u);
  for (const json& c : ref.at("arclines")) {
    const json& p = c.at("path");
    const ArclinePath a = path(p["start_pose"][0], p["start_pose"][1], p["start_pose"][2],
                               p["shape"], p["radius"],
                               {p["segment_length"][0], p["segment_length"][1], p["segment_length"][2]});
    expect_poses(discretize_arcline(a, c.at("resolution")), c.at("poses"),
                 p["shape"].get<std::string>() + " at " + c.at("resolution").dump());
  }
}

}  // namespace
}  // namespace covernet::data::nuscenes
