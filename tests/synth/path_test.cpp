#include "covernet/synth/path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace covernet::synth {
namespace {

using geometry::Pose2;
using geometry::Vec2;
constexpr double kPi = std::numbers::pi;

// The devkit's arcline_path_utils.discretize (d9de17a), transcribed line by line, so that
// the test checks our records against the devkit's reading of them, not our own.
struct DevkitPose { double x, y, yaw; };
double principal_value(double a) { return std::fmod(std::fmod(a + kPi, 2 * kPi) + 2 * kPi, 2 * kPi) - kPi; }
DevkitPose transformation_at_step(DevkitPose p, double step) {
  const double theta = p.yaw * step;
  if (std::abs(p.yaw) < 1e-6) return {p.x * step, p.y * step, theta};
  return {(p.y * (std::cos(theta) - 1.0) + p.x * std::sin(theta)) / p.yaw,
          (p.x * (1.0 - std::cos(theta)) + p.y * std::sin(theta)) / p.yaw, theta};
}
DevkitPose apply(DevkitPose pose, DevkitPose t) {
  return {std::cos(pose.yaw) * t.x - std::sin(pose.yaw) * t.y + pose.x,
          std::sin(pose.yaw) * t.x + std::cos(pose.yaw) * t.y + pose.y, principal_value(pose.yaw + t.yaw)};
}
std::array<int, 3> segment_sign(const std::string& shape) {
  std::array<int, 3> s{};
  s[0] = (shape == "LRL" || shape == "LSL" || shape == "LSR") ? 1 : -1;
  s[1] = shape == "RLR" ? 1 : shape == "LRL" ? -1 : 0;
  s[2] = (shape == "LRL" || shape == "LSL" || shape == "RSL") ? 1 : -1;
  return s;
}
DevkitPose pose_at_length(const nlohmann::ordered_json& a, double pos) {
  const auto len = a["segment_length"].get<std::vector<double>>();
  pos = std::clamp(pos, 0.0, len[0] + len[1] + len[2]);
  DevkitPose result{a["start_pose"][0], a["start_pose"][1], a["start_pose"][2]};
  const auto sign = segment_sign(a["shape"]);
  const double r = a["radius"];
  for (int i = 0; i < 3; ++i) {
    const DevkitPose algebra{1.0, 0.0, sign[i] / r};
    if (pos <= len[i]) return apply(result, transformation_at_step(algebra, pos));
    result = apply(result, transformation_at_step(algebra, len[i]));
    pos -= len[i];
  }
  return result;
}

TEST(PiecePose, QuarterCircleLeftEndsWhereGeometrySaysAndHeadsNorth) {
  const PathPiece piece{{{10.0, 5.0}, 0.0}, 1.0 / 8.0, 8.0 * kPi / 2};
  const Pose2 end = piece_pose_at(piece, piece.length_m);
  EXPECT_NEAR(end.position.x, 18.0, 1e-12);
  EXPECT_NEAR(end.position.y, 13.0, 1e-12);
  EXPECT_NEAR(end.yaw_rad, kPi / 2, 1e-12);
}

TEST(PiecePose, RightArcCurvesClockwise) {
  const PathPiece piece{{{0.0, 0.0}, kPi / 2}, -1.0 / 5.0, 5.0 * kPi / 2};  // heading north, turn right
  const Pose2 end = piece_pose_at(piece, piece.length_m);
  EXPECT_NEAR(end.position.x, 5.0, 1e-12);
  EXPECT_NEAR(end.position.y, 5.0, 1e-12);
  EXPECT_NEAR(end.yaw_rad, 0.0, 1e-12);
}

TEST(Path, ChainIsContinuousAndDropsEmptyPieces) {
  const Path path = Path::chain({{0, 0}, 0.0}, {{0.0, 3.0}, {0.1, 0.0}, {1.0 / 6.0, 6.0 * kPi / 2}, {0.0, 2.0}});
  ASSERT_EQ(path.pieces().size(), 3u);
  EXPECT_NEAR(path.length_m(), 5.0 + 3 * kPi, 1e-12);
  for (std::size_t i = 1; i < path.pieces().size(); ++i) {
    const PathPiece& prev = path.pieces()[i - 1];
    const Pose2 end = piece_pose_at(prev, prev.length_m);
    EXPECT_NEAR((end.position - path.pieces()[i].start.position).norm(), 0.0, 1e-12);
  }
  EXPECT_NEAR(path.end().position.x, 9.0, 1e-12);
  EXPECT_NEAR(path.end().position.y, 8.0, 1e-12);
  EXPECT_DOUBLE_EQ(path.curvature_at(4.0), 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(path.curvature_at(1.0), 0.0);
  EXPECT_THROW(Path::chain({{0, 0}, 0.0}, {{0.0, 0.0}}), std::invalid_argument);
}

TEST(ArclineRecords, DevkitDiscretizationLiesOnOurCenterline) {
  const Path path = Path::chain({{100, 50}, 0.3}, {{0.0, 4.0}, {-1.0 / 9.0, 9.0 * kPi / 2}, {0.0, 3.0}, {1.0 / 20, 10.0}});
  const nlohmann::ordered_json records = arcline_records(path);
  ASSERT_EQ(records.size(), path.pieces().size());
  EXPECT_EQ(records[0]["shape"], "LSR");
  EXPECT_EQ(records[1]["shape"], "RSR");
  EXPECT_EQ(records[3]["shape"], "LSL");
  double offset = 0.0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const double length = path.pieces()[i].length_m;
    for (double s = 0.25; s <= length; s += 0.25) {
      const DevkitPose d = pose_at_length(records[i], s);
      const Pose2 ours = path.pose_at(offset + s);
      EXPECT_NEAR(d.x, ours.position.x, 1e-9) << "piece " << i << " s " << s;
      EXPECT_NEAR(d.y, ours.position.y, 1e-9);
      EXPECT_NEAR(geometry::wrap_angle(d.yaw - ours.yaw_rad), 0.0, 1e-9);
    }
    const DevkitPose end = pose_at_length(records[i], length);
    EXPECT_NEAR(end.x, records[i]["end_pose"][0].get<double>(), 1e-9);
    EXPECT_NEAR(end.y, records[i]["end_pose"][1].get<double>(), 1e-9);
    offset += length;
  }
}

TEST(BufferPath, IsCounterClockwiseStripOfTheRightWidth) {
  const Path path = Path::chain({{0, 0}, kPi}, {{0.0, 10.0}});
  const auto polygon = buffer_path(path, 1.5, 2.0);
  double area = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Vec2 p = polygon[i], q = polygon[(i + 1) % polygon.size()];
    area += 0.5 * (p.x * q.y - q.x * p.y);
  }
  EXPECT_NEAR(area, 30.0, 1e-9);
}

}  // namespace
}  // namespace covernet::synth
