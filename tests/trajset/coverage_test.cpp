#include "covernet/trajset/coverage.hpp"

#include <gtest/gtest.h>

#include "covernet/core/error.hpp"
#include "test_sets.hpp"

namespace covernet::trajset {
namespace {

TEST(Coverage, HandComputedNearestAndFractions) {
  const TrajectorySet set = testing::points_on_a_line({0, 10});
  const TrajectorySet held_out = testing::points_on_a_line({1, 4, 6, 12, 10});
  const Nearest nearest = nearest_elements(set, held_out, Metric::kMax, false);
  EXPECT_EQ(nearest.distance_m, (std::vector<double>{1, 4, 4, 2, 0}));
  EXPECT_EQ(nearest.element, (std::vector<std::size_t>{0, 0, 1, 1, 1}));
  // 1 m: {1, 10} -> 2/5; 2 m (inclusive): + 12 -> 3/5; 4 m: all.
  EXPECT_EQ(coverage_at(nearest, {1.0, 2.0, 3.9, 4.0}),
            (std::vector<double>{0.4, 0.6, 0.6, 1.0}));
}

TEST(Coverage, WithinIsDecidedInFloat32AsTheCoverDecides) {
  // 2 + 1e-9 m rounds to 2.0f: covered at 2 m, though `d <= 2.0` in double says no (the
  // experiment's old rule). 2 + 1e-6 m is 4 float32 ulps above 2: not covered.
  const std::vector<double> d = {2.0 + 1e-9, 2.0 + 1e-6, 1.0};
  EXPECT_FALSE(d[0] <= 2.0);
  EXPECT_EQ(coverage_at(d, {2.0}), std::vector<double>{2.0 / 3.0});
  EXPECT_EQ(coverage_at(d, {0.5, 1.0, 2.000001}), (std::vector<double>{0.0, 1.0 / 3.0, 1.0}));
  Nearest nearest;
  nearest.distance_m = d;
  EXPECT_EQ(coverage_at(nearest, {2.0}), coverage_at(d, {2.0}));
  EXPECT_EQ(coverage_at(std::vector<double>{}, {2.0}), std::vector<double>{0.0});
}

TEST(Coverage, MetricsDifferAsDefined) {
  // One element at the origin for 2 steps; a trajectory 3 m then 4 m away.
  const TrajectorySet set(1, 2, {0, 0, 0, 0});
  const TrajectorySet t(1, 2, {3, 0, 0, 4});
  EXPECT_DOUBLE_EQ(nearest_elements(set, t, Metric::kMax, false).distance_m[0], 4.0);
  EXPECT_DOUBLE_EQ(nearest_elements(set, t, Metric::kMean, false).distance_m[0], 3.5);
  EXPECT_NEAR(nearest_elements(set, t, Metric::kRms, false).distance_m[0], std::sqrt(12.5), 1e-12);
}

TEST(Coverage, NearestIsTheExhaustiveMinimum) {
  const TrajectorySet set = testing::sampled(200, 1);
  const TrajectorySet held_out = testing::sampled(300, 2);
  for (Metric metric : {Metric::kMax, Metric::kMean, Metric::kRms}) {
    const Nearest nearest = nearest_elements(set, held_out, metric, false);
    for (std::size_t i = 0; i < held_out.size(); i += 13) {
      double best = 1e300;
      for (std::size_t k = 0; k < set.size(); ++k) {
        best = std::min(best, trajectory_distance(held_out.trajectory(i), set.trajectory(k), metric));
      }
      EXPECT_EQ(nearest.distance_m[i], best);
      EXPECT_EQ(trajectory_distance(held_out.trajectory(i), set.trajectory(nearest.element[i]), metric), best);
    }
  }
}

TEST(Coverage, RejectsEmptySetsAndHorizonMismatch) {
  EXPECT_THROW(nearest_elements(TrajectorySet(0, 1, {}), testing::points_on_a_line({1}), Metric::kMax, false),
               InputError);
  EXPECT_THROW(nearest_elements(testing::points_on_a_line({1}), TrajectorySet(1, 2, {0, 0, 0, 0}),
                                Metric::kMax, false),
               InputError);
  EXPECT_EQ(coverage_at(Nearest{}, {1.0}), std::vector<double>{0.0});
}

TEST(CoverageCurve, SetsShrinkAsEpsilonGrows) {
  const TrajectorySet candidates = testing::sampled(2000, 4);
  const auto curve = fixed_cover_curve(candidates, {1.0, 2.0, 4.0, 8.0}, false);
  ASSERT_EQ(curve.size(), 4u);
  for (std::size_t i = 1; i < curve.size(); ++i) {
    EXPECT_LT(curve[i].set_size, curve[i - 1].set_size);
  }
  EXPECT_EQ(curve[1].epsilon_m, 2.0);
}

}  // namespace
}  // namespace covernet::trajset
