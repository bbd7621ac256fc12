#include "covernet/trajset/coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "covernet/core/error.hpp"
#include "dynamic_test_sets.hpp"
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

// numpy's default ("linear") quantile, worked out by hand: h = (n - 1) q between sorted
// neighbours; np.quantile gives the same doubles.
TEST(Quantile, LinearAsNumpyByHand) {
  const std::vector<double> four = {1, 2, 3, 4};
  EXPECT_EQ(quantile_linear(four, 0.0), 1.0);
  EXPECT_EQ(quantile_linear(four, 0.5), 2.5);   // h = 1.5
  EXPECT_EQ(quantile_linear(four, 0.1), 1.3);   // h = 0.3: 1 + 0.3
  EXPECT_EQ(quantile_linear(four, 0.9), 3.7);   // h = 2.7: 4 - (1 - 0.7), numpy's form for g >= 0.5
  EXPECT_EQ(quantile_linear(four, 1.0), 4.0);
  const std::vector<double> ten = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(quantile_linear(ten, 0.99), 9.91);  // np.percentile(range(1, 11), 99)
  EXPECT_EQ(quantile_linear(ten, 0.5), 5.5);
  EXPECT_EQ(quantile_linear(std::vector<double>{0, 10}, 0.95), 9.5);
  EXPECT_EQ(quantile_linear(std::vector<double>{5}, 0.37), 5.0);
  EXPECT_EQ(quantile_linear(std::vector<double>{2, 2, 2}, 0.5), 2.0);
  EXPECT_THROW(quantile_linear(std::vector<double>{}, 0.5), InputError);
  EXPECT_THROW(quantile_linear(four, 1.5), InputError);
  EXPECT_THROW(quantile_linear(four, NAN), InputError);
  EXPECT_THROW(quantile_linear(std::vector<double>{2, 1}, 0.5), InputError);
}

TEST(Quantile, SummaryOfUnsortedDistances) {
  const std::vector<double> d = {3, 1, 2, 4, 0};  // sorted 0..4: h = 4 q
  const DistanceSummary s = summarise_distances(d);
  EXPECT_EQ(s.count, 5u);
  EXPECT_EQ(s.min_m, 0.0);
  EXPECT_DOUBLE_EQ(s.p10_m, 0.4);
  EXPECT_EQ(s.p50_m, 2.0);
  EXPECT_DOUBLE_EQ(s.p90_m, 3.6);
  EXPECT_DOUBLE_EQ(s.p95_m, 3.8);
  EXPECT_DOUBLE_EQ(s.p99_m, 3.96);
  EXPECT_EQ(s.max_m, 4.0);
  EXPECT_EQ(s.mean_m, 2.0);
  const DistanceSummary none = summarise_distances(std::vector<double>{});
  EXPECT_EQ(none.count, 0u);
  EXPECT_TRUE(std::isnan(none.p50_m) && std::isnan(none.mean_m) && std::isnan(none.max_m));
}

// T = 12 points at 0.5 s of a straight path at x_m: y = v t + a t^2 / 2.
std::vector<float> straight(double v, double a, float x_m = 0.0f) {
  std::vector<float> xy;
  for (int k = 1; k <= 12; ++k) {
    const double t = 0.5 * k;
    xy.push_back(x_m);
    xy.push_back(static_cast<float>(v * t + 0.5 * a * t * t));
  }
  return xy;
}

TrajectorySet stack(const std::vector<std::vector<float>>& trajectories) {
  std::vector<float> xy;
  for (const auto& t : trajectories) xy.insert(xy.end(), t.begin(), t.end());
  return TrajectorySet(trajectories.size(), 12, std::move(xy));
}

// Two straight profiles (keep speed; +1 m/s^2) and one fixed element parked 20 m to the
// right, 1 m ahead. RK4 is exact on straight lines at constant acceleration and linear
// in the speed, so each profile at speed v is y = v t (+ t^2 / 2) up to float rounding.
DynamicSet straight_hybrid() {
  DynamicSet set;
  set.profiles = {ControlProfile::constant(0.0, 0.0), ControlProfile::constant(0.0, 1.0)};
  std::vector<float> parked;
  for (int k = 0; k < 12; ++k) parked.insert(parked.end(), {20.0f, 1.0f});
  set.fixed = TrajectorySet(1, 12, parked);
  set.hybrid = true;
  return set;
}

TEST(StateCoverage, EachTrajectoryAgainstTheSetAtItsOwnSpeed) {
  const DynamicSet set = straight_hybrid();
  std::vector<float> parked;
  for (int k = 0; k < 12; ++k) parked.insert(parked.end(), {20.0f, 0.0f});
  // A: 10 m/s straight at 10 m/s: profile 0 exactly. B: the same path, but the agent
  // drives 9.5 m/s: profile 0 ends 3 m short (profile 1 is 15 m off). C: accelerating at
  // 1 m/s^2 from 10: profile 1. D: parked 20 m right at 0 m/s: the fixed element, 1 m off.
  // E: 9.55 m/s, between speed knots: the interpolation of profile 0 is still exact.
  const TrajectorySet trajectories =
      stack({straight(10, 0), straight(10, 0), straight(10, 1), parked, straight(9.55, 0)});
  const std::vector<float> speeds = {10.0f, 9.5f, 10.0f, 0.0f, 9.55f};
  const StateCoverage c = coverage_of_dynamic_set(set, trajectories, speeds, {0.5, 2.0, 2.99, 3.01},
                                                  Metric::kMax, false);
  const std::vector<double> expected = {0, 3, 0, 1, 0};
  for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(c.nearest.distance_m[i], expected[i], 1e-4) << i;
  EXPECT_EQ(c.nearest.element, (std::vector<std::size_t>{0, 0, 1, 2, 0}));
  // 0.5 m: A, C, E; 2 m: + D; 3 m: + B (3 m is well within 2.99..3.01 of rounding).
  EXPECT_EQ(c.covered, (std::vector<double>{0.6, 0.8, 0.8, 1.0}));
  EXPECT_EQ(c.mean_elements, 3.0);
  EXPECT_EQ(c.max_elements, 3u);
  EXPECT_EQ(c.distance.count, 5u);
  EXPECT_NEAR(c.distance.max_m, 3.0, 1e-4);
  EXPECT_NEAR(c.distance.p50_m, 0.0, 1e-4);
  EXPECT_NEAR(c.distance.mean_m, 0.8, 1e-4);
  EXPECT_GE(c.seconds, 0.0);
  // The same path at the speed it was driven is covered; at another speed it is not.
  const StateCoverage b_fast = coverage_of_dynamic_set(set, stack({straight(10, 0)}), std::vector<float>{9.5f},
                                                       {2.0}, Metric::kMax, false);
  EXPECT_EQ(b_fast.covered, std::vector<double>{0.0});
  // Mean metric: B's gap is 0.5 t, whose mean over t = 0.5 .. 6 s is 0.5 * 3.25 m.
  const StateCoverage mean = coverage_of_dynamic_set(set, trajectories, speeds, {2.0}, Metric::kMean, false);
  EXPECT_NEAR(mean.nearest.distance_m[1], 0.5 * 3.25, 1e-4);
}

TEST(StateCoverage, WithinIsDecidedInFloat32) {
  // Nearest is the fixed element exactly 2 m to the right (the profiles, at 0 m/s, stay at
  // the origin 100 m away): covered at 2 - 1e-8 m, which is 2.0f, though not in double.
  DynamicSet set = straight_hybrid();
  std::vector<float> query, fixed;
  for (int k = 1; k <= 12; ++k) {
    query.insert(query.end(), {100.0f, 0.25f * static_cast<float>(k)});
    fixed.insert(fixed.end(), {102.0f, 0.25f * static_cast<float>(k)});
  }
  set.fixed = TrajectorySet(1, 12, fixed);
  const StateCoverage c = coverage_of_dynamic_set(set, TrajectorySet(1, 12, query), std::vector<float>{0.0f},
                                                  {2.0 - 1e-8, 2.0, 1.9999998}, Metric::kMax, false);
  ASSERT_EQ(c.nearest.distance_m[0], 2.0);
  EXPECT_EQ(c.nearest.element[0], 2u);
  EXPECT_FALSE(c.nearest.distance_m[0] <= 2.0 - 1e-8);
  EXPECT_EQ(c.covered, (std::vector<double>{1.0, 1.0, 0.0}));
}

// A hybrid set of some profiles of the small grid and every 25th of other futures.
DynamicSet sampled_hybrid() {
  DynamicSet set;
  const std::vector<ControlProfile> grid = testing::small_grid();
  for (std::size_t p = 0; p < grid.size(); p += 3) set.profiles.push_back(grid[p]);
  const TrajectorySet other = testing::sampled(2000, 9);
  std::vector<std::size_t> every;
  for (std::size_t i = 0; i < other.size(); i += 25) every.push_back(i);
  set.fixed = other.subset(every);
  set.hybrid = true;
  return set;
}

TEST(StateCoverage, AtOneSharedSpeedIsFixedCoverageOfTheExpandedSet) {
  const DynamicSet set = sampled_hybrid();
  const TrajectorySet trajectories = testing::sampled(700, 5);
  const std::vector<float> speeds(trajectories.size(), 7.3f);
  const TrajectorySet expanded = set.materialise(7.3f);
  const std::vector<double> eps = {0.5, 1.0, 2.0, 4.0};
  for (Metric metric : {Metric::kMax, Metric::kMean, Metric::kRms}) {
    const StateCoverage c = coverage_of_dynamic_set(set, trajectories, speeds, eps, metric, false);
    const Nearest fixed = nearest_elements(expanded, trajectories, metric, false);
    EXPECT_EQ(c.nearest.distance_m, fixed.distance_m) << metric_name(metric);
    EXPECT_EQ(c.nearest.element, fixed.element) << metric_name(metric);
    EXPECT_EQ(c.covered, coverage_at(fixed, eps)) << metric_name(metric);
    EXPECT_EQ(c.mean_elements, static_cast<double>(expanded.size()));
  }
}

TEST(StateCoverage, EqualsTheSetMaterialisedPerTrajectory) {
  // More trajectories than one batch of materialised profiles holds (4096 at most), in
  // random speed order: each agrees with its own materialise(speed), element included.
  const DynamicSet set = sampled_hybrid();
  const testing::SampledWithSpeeds s = testing::sampled_with_speeds(6000, 21);
  const StateCoverage c = coverage_of_dynamic_set(set, s.futures, s.speeds, {2.0}, Metric::kMax, false);
  for (std::size_t i = 0; i < s.futures.size(); i += 37) {
    const TrajectorySet at = set.materialise(s.speeds[i]);
    const TrajectorySet one = s.futures.subset(std::vector<std::size_t>{i});
    const Nearest expected = nearest_elements(at, one, Metric::kMax, false);
    EXPECT_EQ(c.nearest.distance_m[i], expected.distance_m[0]) << i;
    EXPECT_EQ(c.nearest.element[i], expected.element[0]) << i;
  }
  EXPECT_EQ(nearest_in_dynamic_set(set, s.futures, s.speeds), c.nearest.distance_m);
  EXPECT_EQ(c.max_elements, set.size());
  EXPECT_GT(c.covered[0], 0.2);
  EXPECT_LT(c.covered[0], 1.0);
  EXPECT_LE(c.distance.p10_m, c.distance.p50_m);
  EXPECT_LE(c.distance.p99_m, c.distance.max_m);
}

void expect_input_error(const std::function<void()>& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one containing: " << fragment;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(StateCoverage, RejectsBadInputNamingIt) {
  const DynamicSet set = straight_hybrid();
  const TrajectorySet two = stack({straight(1, 0), straight(2, 0)});
  const auto run = [&](const DynamicSet& s, const TrajectorySet& t, std::vector<float> v) {
    return [=] { coverage_of_dynamic_set(s, t, v, {2.0}, Metric::kMax, false); };
  };
  expect_input_error(run(set, two, {1.0f}), "1 speeds for 2 trajectories");
  expect_input_error(run(set, two, {1.0f, NAN}), "speeds: trajectory 1");
  expect_input_error(run(set, two, {-1.0f, 1.0f}), "speeds: trajectory 0");
  expect_input_error(run(set, two, {1.0f, INFINITY}), "speeds: trajectory 1");
  expect_input_error(run(set, TrajectorySet(1, 2, {0, 1, 0, 2}), {1.0f}), "points per trajectory");
  std::vector<float> bad = straight(1, 0);
  bad[7] = NAN;
  expect_input_error(run(set, stack({bad}), {1.0f}), "trajectories: trajectory 0, point 3, y is NaN");
  expect_input_error(run(DynamicSet{}, two, {1.0f, 1.0f}), "no elements");
  DynamicSet bad_model = set;
  bad_model.model.speed_knots_per_octave = 3;
  expect_input_error(run(bad_model, two, {1.0f, 1.0f}), "speed_knots_per_octave");
  // No trajectories: nothing covered, no distances.
  const StateCoverage none = coverage_of_dynamic_set(set, TrajectorySet(), {}, {2.0}, Metric::kMax, false);
  EXPECT_EQ(none.covered, std::vector<double>{0.0});
  EXPECT_EQ(none.distance.count, 0u);
  EXPECT_EQ(none.max_elements, 0u);
}

}  // namespace
}  // namespace covernet::trajset
