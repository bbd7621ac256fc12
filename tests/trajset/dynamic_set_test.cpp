// Dynamic sets: materialisation, the profile x candidate relation, the greedy over
// profiles, and that a pruned set covers exactly what it claims.

#include "covernet/trajset/dynamic_set.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/distance.hpp"
#include "dynamic_test_sets.hpp"

namespace covernet::trajset {
namespace {

TEST(DynamicSet, SpeedKnots) {
  // n = 4: 0, 0.25, .., 1.75 (knots 0..7), then 2, 2.5, 3, 3.5 (8..11), 4, 5, 6, 7, 8, 10 ..
  EXPECT_EQ(knot_speed(7, 4), 1.75);
  EXPECT_EQ(knot_speed(8, 4), 2.0);
  EXPECT_EQ(knot_speed(11, 4), 3.5);
  EXPECT_EQ(knot_speed(12, 4), 4.0);
  EXPECT_EQ(knot_speed(13, 4), 5.0);
  EXPECT_EQ(knot_speed(17, 4), 10.0);
  EXPECT_EQ(speed_knot(0.0f, 4).knot, 0u);
  EXPECT_EQ(speed_knot(0.0f, 4).weight, 0.0f);
  EXPECT_EQ(speed_knot(1.875f, 4).knot, 7u);
  EXPECT_EQ(speed_knot(1.875f, 4).weight, 0.5f);
  EXPECT_EQ(speed_knot(2.0f, 4).knot, 8u);
  EXPECT_EQ(speed_knot(2.0f, 4).weight, 0.0f);
  EXPECT_EQ(speed_knot(5.75f, 4).knot, 13u);
  EXPECT_EQ(speed_knot(5.75f, 4).weight, 0.75f);
  EXPECT_EQ(speed_knot(9.0f, 4).knot, 16u);
  EXPECT_EQ(speed_knot(9.0f, 4).weight, 0.5f);
  // Every speed lies in its knot interval.
  for (float v = 0.0f; v < 40.0f; v += 0.0137f) {
    const SpeedKnot k = speed_knot(v, 64);
    ASSERT_LE(knot_speed(k.knot, 64), v);
    ASSERT_GT(knot_speed(k.knot + 1, 64), v);
  }
  DynamicSetModel model;
  model.speed_knots_per_octave = 48;
  EXPECT_NE(model.validate().find("speed_knots_per_octave"), std::string::npos);
}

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
  EXPECT_THROW(set.materialise(-1.0), std::invalid_argument);
  EXPECT_THROW(set.materialise(NAN), std::invalid_argument);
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

TEST(DynamicSet, ProfileTableHoldsTheIntegrationsMirrorsIncluded) {
  // The table copies left turns from right turns (x negated): they must equal the
  // integration itself, value for value.
  const auto profiles = make_control_profiles(ControlGridOptions{});
  DynamicSetModel model;
  const std::vector<float> speeds = {0.0f, 0.4f, 1.1f, 3.7f, 9.2f, 17.5f};
  const ProfileTable table(model, profiles, speeds);
  std::size_t compared = 0;
  for (float v : speeds) {
    const std::size_t k = speed_knot(v, model.speed_knots_per_octave).knot;
    for (std::size_t knot : {k, k + 1}) {
      ASSERT_TRUE(table.has_knot(knot));
      for (std::size_t p = 0; p < profiles.size(); ++p) {
        const TrajectorySet direct =
            bicycle_trajectory(model.bicycle, profiles[p], knot_speed(knot, model.speed_knots_per_octave));
        const float* planar = table.knot_trajectory(p, knot);
        for (std::size_t t = 0; t < 12; ++t) {
          ASSERT_EQ(planar[t], direct.trajectory(0)[2 * t]) << "profile " << p << " knot " << knot;
          ASSERT_EQ(planar[12 + t], direct.trajectory(0)[2 * t + 1]) << "profile " << p << " knot " << knot;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 12u * profiles.size());
}

// A relation by hand: p0 = {0, 1, 2}, p1 = {2, 3, 4}, p2 = {0, 4}, p3 = {}.
CoverRelation hand_relation() {
  CoverRelation r;
  r.n_profiles = 4;
  r.n_candidates = 6;  // candidate 5 is covered by nobody
  r.offsets = {0, 3, 6, 8, 8};
  r.candidates = {0, 1, 2, 2, 3, 4, 0, 4};
  return r;
}

TEST(DynamicSet, GreedyPicksMostUncoveredTiesToLowestIndex) {
  DynamicCoverOptions options;
  const DynamicCoverResult all = greedy_profile_cover(hand_relation(), options);
  // p0 and p1 tie at 3: p0 first; then p1 adds {3, 4}; p2 adds nothing; 5 stays uncovered.
  EXPECT_EQ(all.chosen, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(all.n_covered, 5u);
  EXPECT_EQ(all.covered, (std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0}));
  options.min_new_candidates = 3;  // p1 would add 2: stop
  EXPECT_EQ(greedy_profile_cover(hand_relation(), options).chosen, (std::vector<std::size_t>{0}));
  options.min_new_candidates = 1;
  options.max_profiles = 1;
  EXPECT_EQ(greedy_profile_cover(hand_relation(), options).chosen.size(), 1u);
}

using Sampled = testing::SampledWithSpeeds;
Sampled sampled(std::size_t n, std::uint64_t seed) { return testing::sampled_with_speeds(n, seed); }
using testing::small_grid;

TEST(DynamicSet, RelationMatchesMaterialisationPairByPair) {
  const Sampled c = sampled(200, 11);
  const auto profiles = small_grid();
  DynamicSetModel model;
  const ProfileTable table(model, profiles, c.speeds);
  const CoverRelation relation = profile_cover_relation(table, c.futures, c.speeds, 2.0, false);
  DynamicSet all;
  all.profiles = profiles;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < c.futures.size(); ++i) {
    const TrajectorySet at = all.materialise(c.speeds[i]);
    for (std::size_t p = 0; p < profiles.size(); ++p) {
      const bool close = within(trajectory_distance(at.trajectory(p), c.futures.trajectory(i), Metric::kMax), 2.0);
      const auto row = relation.covered_by(p);
      const bool listed = std::binary_search(row.begin(), row.end(), static_cast<std::uint32_t>(i));
      ASSERT_EQ(close, listed) << "profile " << p << ", candidate " << i;
      pairs += close;
    }
  }
  EXPECT_EQ(pairs, relation.candidates.size());
  EXPECT_GT(pairs, 0u);
}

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
