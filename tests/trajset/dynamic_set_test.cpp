// Dynamic sets: materialisation (one agent and many), and that a pruned set covers
// exactly what it claims. The steps of the pruning are tested in profile_table_test.cpp
// and profile_cover_test.cpp.

#include "covernet/trajset/dynamic_set.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <span>

#include "covernet/core/error.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/distance.hpp"
#include "dynamic_test_sets.hpp"

namespace covernet::trajset {
namespace {

TEST(DynamicSet, MaterialisesProfilesThenFixedAtKnotsExactly) {
  DynamicSet set;
  set.model.speed_knots_per_octave = 4;  // 5.0 is knot 13; 5.1 lies between 5 and 6
  set.profiles = {ControlProfile::constant(0.0, 1.0), ControlProfile::constant(2.0, -0.5)};
  std::vector<float> fixed(24, 0.0f);
  fixed[23] = 7.0f;
  set.fixed = TrajectorySet(1, 12, fixed);
  set.hybrid = true;
  const TrajectorySet at = set.materialise(5.0);  // a knot: weight 0
  ASSERT_EQ(at.size(), 3u);
  ASSERT_EQ(at.horizon(), 12u);
  const TrajectorySet direct = bicycle_trajectory(set.model.bicycle, set.profiles[1], 5.0);
  for (std::size_t i = 0; i < 24; ++i) EXPECT_EQ(at.trajectory(1)[i], direct.trajectory(0)[i]) << i;
  // Straight at 1 m/s^2 from 5 m/s: y(6) = 30 + 18.
  EXPECT_FLOAT_EQ(at.trajectory(0)[23], 48.0f);
  EXPECT_EQ(at.trajectory(2)[23], 7.0f);  // the fixed part, unchanged
  // Between knots: linear in speed; a straight line at constant acceleration is linear
  // in v0, so the interpolation is exact there too.
  EXPECT_NEAR(set.materialise(5.1).trajectory(0)[23], 5.1 * 6 + 18, 1e-4);
  EXPECT_THROW(set.materialise(-1.0), InputError);
  EXPECT_THROW(set.materialise(NAN), InputError);
}

// The rule of dynamic_set.hpp written out once more, from the integration itself: each
// profile at the two knots around float(v), interpolated in float32.
std::vector<float> by_the_rule(const DynamicSet& set, float v) {
  const int n = set.model.speed_knots_per_octave;
  const detail::SpeedKnot k = detail::speed_knot(v, n);
  std::vector<float> out;
  for (const ControlProfile& p : set.profiles) {
    const TrajectorySet a = bicycle_trajectory(set.model.bicycle, p, detail::knot_speed(k.knot, n));
    const TrajectorySet b = bicycle_trajectory(set.model.bicycle, p, detail::knot_speed(k.knot + 1, n));
    for (std::size_t i = 0; i < a.values().size(); ++i) {
      out.push_back(a.values()[i] + k.weight * (b.values()[i] - a.values()[i]));
    }
  }
  out.insert(out.end(), set.fixed.values().begin(), set.fixed.values().end());
  return out;
}

bool same_bits(std::span<const float> a, std::span<const float> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(DynamicSet, MaterialiseManyIsMaterialiseBitForBit) {
  // Mirrored profiles (the table copies left turns from right ones), a steering-angle
  // profile, a two-segment one and a fixed part; speeds at knots, between them, at 0 and
  // repeated.
  DynamicSet set;
  set.profiles = testing::small_grid();
  ControlProfile steer;
  steer.input = SteeringInput::kSteerAngle;
  steer.segments = {{2.0, 0.05, 1.0}, {6.0, -0.1, -2.0}};
  set.profiles.push_back(steer);
  std::vector<float> fixed(48);
  for (std::size_t i = 0; i < fixed.size(); ++i) fixed[i] = 0.25f * static_cast<float>(i);
  set.fixed = TrajectorySet(2, 12, fixed);
  set.hybrid = true;
  const std::vector<float> speeds = {0.0f, 0.37f, 1.0f, 2.0f, 5.1f, 7.3f, 0.37f, 19.95f};
  const std::vector<float> all = set.materialise_many(speeds);
  const std::size_t per_set = set.size() * 12 * 2;
  ASSERT_EQ(all.size(), speeds.size() * per_set);
  for (std::size_t b = 0; b < speeds.size(); ++b) {
    const std::span<const float> slice(all.data() + b * per_set, per_set);
    EXPECT_TRUE(same_bits(slice, set.materialise(speeds[b]).values())) << "speed " << speeds[b];
    EXPECT_TRUE(same_bits(slice, by_the_rule(set, speeds[b]))) << "speed " << speeds[b];
  }
  EXPECT_TRUE(set.materialise_many({}).empty());
  const std::vector<float> negative = {1.0f, -0.1f};
  EXPECT_THROW(set.materialise_many(negative), InputError);
  set.fixed = TrajectorySet(1, 6, std::vector<float>(12, 0.0f));  // not the model's horizon
  EXPECT_THROW(set.materialise_many(speeds), InputError);
}

TEST(DynamicSet, InterpolationIsWithinCentimetresOfDirectIntegration) {
  // The default grid at the default knots, at speeds between knots (near the max(v, 1)
  // kink too, and where tight low-speed circles bend fastest in speed).
  const auto profiles = make_control_profiles(ControlGridOptions{});
  DynamicSet set;
  set.profiles = profiles;
  double worst = 0.0, worst_v = 0.0;
  std::size_t worst_p = 0;
  for (double v : {0.05, 0.37, 0.95, 1.04, 2.55, 6.66, 13.33, 19.95}) {
    const TrajectorySet at = set.materialise(v);
    for (std::size_t p = 0; p < profiles.size(); p += 7) {
      const TrajectorySet direct = bicycle_trajectory(set.model.bicycle, profiles[p], static_cast<float>(v));
      const double d = trajectory_distance(at.trajectory(p), direct.trajectory(0), Metric::kMax);
      if (d > worst) {
        worst = d;
        worst_v = v;
        worst_p = p;
      }
    }
  }
  // The worst case is a spiral accelerating through the 1 m/s floor (0.95 m/s, a_lat 4,
  // a_lon 2: about 2 cm); typical errors are millimetres.
  EXPECT_LT(worst, 0.025) << "at " << worst_v << " m/s, lateral " << profiles[worst_p].segments[0].steer
                         << ", longitudinal " << profiles[worst_p].segments[0].accel_mps2;
  EXPECT_GT(worst, 0.0);  // it is an interpolation, not the integration itself
}

using Sampled = testing::SampledWithSpeeds;
Sampled sampled(std::size_t n, std::uint64_t seed) { return testing::sampled_with_speeds(n, seed); }
using testing::small_grid;

TEST(DynamicSet, PrunedSetCoversExactlyWhatItClaims) {
  const Sampled c = sampled(1500, 5);
  const auto profiles = small_grid();
  DynamicCoverOptions options;
  options.epsilon_m = 2.0;
  options.show_progress = false;
  const DynamicCoverResult result = prune_profiles(c.futures, c.speeds, profiles, options);
  ASSERT_GT(result.chosen.size(), 0u);
  EXPECT_LT(result.chosen.size(), profiles.size());
  // A coarse 0.5 m/s^2 grid covers a good part of the sampled futures at 2 m; lane
  // changes and turn windows (not constant controls) stay uncovered.
  EXPECT_GT(result.n_covered, 300u);
  EXPECT_LT(result.n_covered, 1500u);
  DynamicSet set;
  set.model = options.model;
  for (std::size_t p : result.chosen) set.profiles.push_back(profiles[p]);
  const std::vector<double> nearest = nearest_in_dynamic_set(set, c.futures, c.speeds);
  std::size_t covered = 0;
  for (std::size_t i = 0; i < nearest.size(); ++i) {
    ASSERT_EQ(within(nearest[i], 2.0), result.covered[i] == 1) << "candidate " << i;
    covered += within(nearest[i], 2.0);
  }
  EXPECT_EQ(covered, result.n_covered);
}

TEST(DynamicSet, DeterministicAcrossRunsAndThreadCounts) {
  const Sampled c = sampled(800, 9);
  const auto profiles = small_grid();
  DynamicCoverOptions options;
  options.epsilon_m = 3.0;
  options.show_progress = false;
  const DynamicCoverResult a = prune_profiles(c.futures, c.speeds, profiles, options);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const DynamicCoverResult b = prune_profiles(c.futures, c.speeds, profiles, options);
  omp_set_num_threads(threads);
  EXPECT_EQ(a.chosen, b.chosen);
  EXPECT_EQ(a.covered, b.covered);
  EXPECT_EQ(a.pairs, b.pairs);
}

TEST(DynamicSet, BadStatesAreInputErrorsNamingTheRow) {
  std::vector<float> states = {1, 0, 0, 2, 0, 0, NAN, 0, 0};
  try {
    speeds_from_states(states, 3, "s.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.npy: row 2: speed is NaN");
  }
  states[6] = -1.0f;
  EXPECT_THROW(speeds_from_states(states, 3, "s.npy"), InputError);
  states[6] = 1.0f;
  states[8] = INFINITY;
  try {
    speeds_from_states(states, 3, "s.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.npy: row 2: yaw rate is infinite");
  }
  EXPECT_THROW(speeds_from_states(states, 4, "s.npy"), InputError);  // count mismatch
}

}  // namespace
}  // namespace covernet::trajset
