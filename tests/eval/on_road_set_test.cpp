// A set narrowed to the drivable area at each agent's pose, on cases worked out by hand: a
// straight road 4 m wide and elements of two points that stay on it or leave it.

#include "covernet/eval/on_road_set.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "../support/input_error.hpp"

namespace covernet::eval {
namespace {

using trajset::DynamicSet;
using trajset::SpeedConditionedSet;
using trajset::TrajectorySet;

// A road running north along global x = 100, 4 m wide.
class Road final : public DrivableArea {
 public:
  bool contains(double x_m, double /*y_m*/) const override { return std::abs(x_m - 100.0) <= 2.0; }
};
class Nowhere final : public DrivableArea {
 public:
  bool contains(double, double) const override { return false; }
};

// Two points per trajectory, agent frame (x right, y ahead).
TrajectorySet two_points(const std::vector<std::vector<float>>& rows) {
  std::vector<float> xy;
  for (const auto& r : rows) xy.insert(xy.end(), r.begin(), r.end());
  return TrajectorySet(rows.size(), 2, xy);
}

DynamicSet fixed_bin(const std::vector<std::vector<float>>& rows) {
  DynamicSet set;
  set.hybrid = true;
  set.model.bicycle.horizon = 2;
  set.fixed = two_points(rows);
  return set;
}

// e0 straight ahead; e1 drifts right to x = +3 (global 103: off the road); e2 keeps 1 m left.
const std::vector<std::vector<float>> kElements = {{0, 5, 0, 10}, {1, 5, 3, 10}, {-1, 5, -1, 10}};

// An agent at (100, 0) heading north: its right (+x) is global east.
const geometry::AgentFrame kOnTheRoad({100.0, 0.0}, std::numbers::pi / 2);

TEST(StaysOnRoad, TestsEveryPointInTheGlobalFrame) {
  const Road road;
  const geometry::Vec2 right = kOnTheRoad.to_global({1.0, 0.0});
  EXPECT_NEAR(right.x, 101.0, 1e-12);  // the devkit's frame: +x to the agent's right
  EXPECT_NEAR(right.y, 0.0, 1e-12);
  const TrajectorySet e = two_points(kElements);
  EXPECT_TRUE(stays_on_road(e.trajectory(0), kOnTheRoad, road));
  EXPECT_FALSE(stays_on_road(e.trajectory(1), kOnTheRoad, road));  // its first point is on the road
  EXPECT_TRUE(stays_on_road(e.trajectory(2), kOnTheRoad, road));
  // The same element seen by an agent heading east along the road's centre line leaves it.
  EXPECT_FALSE(stays_on_road(e.trajectory(0), geometry::AgentFrame({100.0, 0.0}, 0.0), road));
}

TEST(OnRoadSetCoverage, CountsAndMeasuresOnlyTheElementsThatStayOnTheRoad) {
  const SpeedConditionedSet set = SpeedConditionedSet::from_dynamic_set(fixed_bin(kElements));
  // a: 2.5 m right (itself off the road): e1 is 1.5 m from it but leaves the road; of e0
  //    (2.5 m) and e2 (3.5 m) the nearest is 2.5 m. b: 0.5 m right, 0.5 m from e0.
  //    c: an agent where nothing is drivable: no element is kept.
  const TrajectorySet futures = two_points({{2.5f, 5, 2.5f, 10}, {0.5f, 5, 0.5f, 10}, {0, 5, 0, 10}});
  const Road road;
  const Nowhere nowhere;
  const std::vector<float> speeds{5.0f, 5.0f, 5.0f};
  const std::vector<geometry::AgentFrame> frames(3, kOnTheRoad);
  const std::vector<const DrivableArea*> areas{&road, &road, &nowhere};
  const OnRoadSetCoverage c = on_road_set_coverage(set, futures, speeds, frames, areas, {1.0, 2.0, 4.0}, false);
  EXPECT_EQ(c.kept, (std::vector<std::size_t>{2, 2, 0}));
  EXPECT_DOUBLE_EQ(c.nearest_m[0], 2.5);
  EXPECT_DOUBLE_EQ(c.nearest_m[1], 0.5);
  EXPECT_EQ(c.nearest_m[2], std::numeric_limits<double>::infinity());
  EXPECT_EQ(c.covered, (std::vector<double>{1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0}));
  EXPECT_DOUBLE_EQ(c.mean_kept, 4.0 / 3.0);
  EXPECT_EQ(c.min_kept, 0u);
  EXPECT_EQ(c.max_kept, 2u);
  EXPECT_DOUBLE_EQ(c.mean_elements, 3.0);
  EXPECT_EQ(c.without_elements, 1u);
  EXPECT_EQ(c.off_road, 2u);  // a leaves the road; c has none
}

TEST(OnRoadSetCoverage, AnAgentGetsItsOwnSpeedBinBeforeTheFilter) {
  SpeedConditionedSet set;
  set.edges_mps = {5.0};
  set.bins = {fixed_bin({kElements[0]}), fixed_bin({kElements[1], kElements[2]})};
  ASSERT_EQ(set.validate(), "");
  const TrajectorySet futures = two_points({{0.5f, 5, 0.5f, 10}, {0.5f, 5, 0.5f, 10}});
  const Road road;
  const std::vector<geometry::AgentFrame> frames(2, kOnTheRoad);
  const std::vector<const DrivableArea*> areas{&road, &road};
  // At 2 m/s the bin {e0}: 0.5 m. At 7 m/s the bin {e1, e2}: e1 leaves the road, e2 is 1.5 m.
  const OnRoadSetCoverage c = on_road_set_coverage(set, futures, std::vector<float>{2.0f, 7.0f}, frames, areas,
                                                   {1.0, 2.0}, false);
  EXPECT_EQ(c.kept, (std::vector<std::size_t>{1, 1}));
  EXPECT_DOUBLE_EQ(c.nearest_m[0], 0.5);
  EXPECT_DOUBLE_EQ(c.nearest_m[1], 1.5);
  EXPECT_EQ(c.covered, (std::vector<double>{0.5, 1.0}));
  EXPECT_DOUBLE_EQ(c.mean_elements, 1.5);
}

TEST(OnRoadSetCoverage, RefusesInputsThatDoNotLineUp) {
  const SpeedConditionedSet set = SpeedConditionedSet::from_dynamic_set(fixed_bin(kElements));
  const TrajectorySet futures = two_points({{0, 5, 0, 10}});
  const Road road;
  const std::vector<geometry::AgentFrame> frames(1, kOnTheRoad);
  const std::vector<const DrivableArea*> areas{&road};
  const std::vector<float> speeds{5.0f};
  EXPECT_NE(testing::input_error_of([&] {
              on_road_set_coverage(set, futures, std::vector<float>{}, frames, areas, {2.0}, false);
            }).find("1 trajectories but 0 speeds"),
            std::string::npos);
  const std::vector<const DrivableArea*> none{nullptr};
  EXPECT_NE(testing::input_error_of([&] { on_road_set_coverage(set, futures, speeds, frames, none, {2.0}, false); })
                .find("trajectory 0 has no drivable area"),
            std::string::npos);
  const TrajectorySet three_points(1, 3, std::vector<float>(6, 0.0f));
  EXPECT_NE(testing::input_error_of([&] {
              on_road_set_coverage(set, three_points, speeds, frames, areas, {2.0}, false);
            }).find("the trajectories have 3 points, the set's elements 2"),
            std::string::npos);
}

}  // namespace
}  // namespace covernet::eval
