#include "covernet/eval/off_road.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "covernet/core/error.hpp"

namespace covernet::eval {
namespace {

// Drivable: the half plane x >= 2 m (a hand-made stand-in for the map).
class RightOfTwoMetres final : public DrivableArea {
 public:
  bool contains(double x_m, double /*y_m*/) const override { return x_m >= 2.0; }
};

predict::Trajectory line(double x0, double dx, std::size_t n = 12) {
  predict::Trajectory t;
  for (std::size_t i = 0; i < n; ++i) t.push_back({x0 + dx * double(i), 0.5 * double(i)});
  return t;
}

TEST(DevkitMaskPixel, TruncatesTowardZero) {
  EXPECT_EQ(devkit_mask_pixel(12.39, 4.01).col, 123);
  EXPECT_EQ(devkit_mask_pixel(12.39, 4.01).row, 40);
  // numpy's astype(int): -0.05 m -> pixel 0 (inside), -0.1 m -> -1 (outside).
  EXPECT_EQ(devkit_mask_pixel(-0.05, 0).col, 0);
  EXPECT_EQ(devkit_mask_pixel(-0.1, 0).col, -1);
  EXPECT_EQ(devkit_mask_pixel(1e300, 0).col, std::numeric_limits<std::int64_t>::min());
}

TEST(DevkitMaskDrivableArea, IndexesRowsByYAndColumnsByX) {
  // 3 rows x 4 cols at 10 px/m; only pixel (row 2, col 1) is drivable: x in [0.1, 0.2),
  // y in [0.2, 0.3).
  std::vector<bool> mask(12, false);
  mask[2 * 4 + 1] = true;
  const DevkitMaskDrivableArea area(3, 4, mask);
  EXPECT_TRUE(area.contains(0.15, 0.25));
  EXPECT_TRUE(area.contains(0.1, 0.2));
  EXPECT_FALSE(area.contains(0.25, 0.15));  // transposed
  EXPECT_FALSE(area.contains(0.2, 0.25));
  EXPECT_FALSE(area.contains(0.15, 0.35));  // row 3: outside the mask
  EXPECT_FALSE(area.contains(-5.0, 0.25));
  EXPECT_THROW(DevkitMaskDrivableArea(3, 4, std::vector<bool>(11)), InputError);
}

TEST(OffRoadTestPoints, FewUniquePointsAreTestedAsTheyAre) {
  // A parked agent: 12 equal points -> 1 unique point, tested alone.
  const predict::Trajectory parked(12, {5.0, 6.0});
  EXPECT_EQ(off_road_test_points(parked), (std::vector<geometry::Vec2>{{5, 6}}));
  // Three distinct points with repeats, order of first appearance kept.
  const predict::Trajectory three = {{1, 1}, {1, 1}, {3, 1}, {1, 1}, {2, 2}, {3, 1}};
  EXPECT_EQ(off_road_test_points(three), (std::vector<geometry::Vec2>{{1, 1}, {3, 1}, {2, 2}}));
  // Four or more: the spline's 200 points, starting and ending near the ends.
  const auto dense = off_road_test_points(line(0, 1));
  ASSERT_EQ(dense.size(), 200u);
  EXPECT_NEAR(dense.front().x, 0.0, 1e-6);
  EXPECT_NEAR(dense.back().x, 11.0, 1e-6);
}

TEST(OffRoadRate, CountsModesLeavingTheArea) {
  const RightOfTwoMetres area;
  predict::Prediction p;
  p.instance_token = std::string(1, 'i');  // not a literal: GCC 12 -Wrestrict false positive
  p.sample_token = std::string(1, 's');
  p.modes = {line(2.5, 1), line(0.0, 1), line(3.0, -0.5), line(2.0, 0.0)};
  p.probabilities = {0.25, 0.25, 0.25, 0.25};
  // Mode 0 stays right of 2 m; mode 1 starts at 0; mode 2 ends at -2.5; mode 3 runs on
  // x = 2 exactly (a straight line: the spline stays on it to rounding; inside).
  EXPECT_FALSE(mode_off_road(p.modes[0], area));
  EXPECT_TRUE(mode_off_road(p.modes[1], area));
  EXPECT_TRUE(mode_off_road(p.modes[2], area));
  EXPECT_DOUBLE_EQ(off_road_rate(p, area), 0.5 + (mode_off_road(p.modes[3], area) ? 0.25 : 0.0));
  p.modes.resize(3);
  p.probabilities.resize(3);
  EXPECT_DOUBLE_EQ(off_road_rate(p, area), 2.0 / 3.0);
}

TEST(OffRoadRate, TestsTheSplineNotThePoints) {
  // A V whose apex (2, 2) lies just off a road that starts at x = 2.1 m: the devkit
  // tests the smoothing spline (s = 0.1 m^2), not the points, and the spline cuts the
  // corner inward (scipy: min x = 2.22693 m), so the mode counts as on the road.
  struct RightOf final : DrivableArea {
    double x0;
    explicit RightOf(double x) : x0(x) {}
    bool contains(double x_m, double) const override { return x_m >= x0; }
  };
  const predict::Trajectory v = {{6, 0}, {4, 1}, {2, 2}, {4, 3}, {6, 4}};
  double min_x = 1e9;
  for (const auto& q : off_road_test_points(v)) min_x = std::min(min_x, q.x);
  EXPECT_NEAR(min_x, 2.2269255697217876, 1e-9);
  EXPECT_FALSE(RightOf(2.1).contains(2.0, 2.0));
  EXPECT_FALSE(mode_off_road(v, RightOf(2.1)));
  EXPECT_TRUE(mode_off_road(v, RightOf(2.3)));
}

TEST(OffRoadOptions, Validate) {
  EXPECT_NE((OffRoadOptions{1, 0.1}).validate().find("number_of_points = 1: must be at least 2"), std::string::npos);
  EXPECT_NE((OffRoadOptions{200, -1.0}).validate().find("smoothing_m2 = "), std::string::npos);
  EXPECT_EQ(OffRoadOptions{}.validate(), "");
}

}  // namespace
}  // namespace covernet::eval
