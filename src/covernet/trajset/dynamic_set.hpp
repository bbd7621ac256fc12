#pragma once
// Dynamic and hybrid trajectory sets (paper §3.3): a set of control profiles whose
// trajectories are integrated from the agent's present state, so that they differ per
// agent, plus (hybrid) a fixed part for what the profiles do not cover.
//
// Materialisation — the one rule, used by the pruning and by every consumer alike:
// for an agent at speed v (taken as float32, as STATES.npy holds it), each profile's
// trajectory is the linear interpolation, in speed, between the profile's bicycle-model
// trajectories at the two speed knots v_k <= v < v_{k+1} around it, computed in float32
// as a + w (b - a) with w = (v - v_k) / (v_{k+1} - v_k) (double, then float32). Knots,
// for n = speed_knots_per_octave (a power of two, default 64): every 1/n m/s below 2 m/s,
// then n per octave [2^j, 2^(j+1)) (spacing 2^j / n) — all exact binary fractions.
// Spacing grows with speed because a profile's trajectory bends fastest in speed at low
// speed (tight circles: heading ~ a_lat t / max(v, 1)), so the interpolation error stays
// millimetres at most speeds and under 2.5 cm over the whole default grid (tested; the
// worst is a spiral accelerating through the 1 m/s floor), far below any useful epsilon.
// The knot trajectories are RK4 integrations (bicycle_model.hpp). Interpolation is what
// makes pruning over many profiles x many candidates cheap (each profile is integrated
// once per knot, not once per candidate), and because the cover
// and every consumer materialise the same way, a set covers exactly what it claims.
// A set materialises as [K, T, 2]: profiles first, then the fixed trajectories.
//
// Only the speed enters: the model's state is (x, y, theta, v) with the agent at the
// origin heading +y; the profiles are the controls, replacing the present longitudinal
// acceleration and yaw rate over the horizon.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "covernet/trajset/bicycle_model.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct DynamicSetModel {
  BicycleModelOptions bicycle;
  // Knots of the speed interpolation (above): 1/n m/s apart below 2 m/s, n per octave
  // above. A power of two in [1, 4096].
  int speed_knots_per_octave = 64;

  std::string validate() const;  // empty when valid
};

// A state-dependent set: dynamic (no fixed part) or hybrid.
struct DynamicSet {
  DynamicSetModel model;
  std::vector<ControlProfile> profiles;
  TrajectorySet fixed;      // [F, T, 2] agent frame; empty for a dynamic set
  bool hybrid = false;
  double epsilon_m = 0.0;   // the tolerance it was built for (informational)

  std::size_t size() const { return profiles.size() + fixed.size(); }
  std::size_t horizon() const { return model.bicycle.horizon; }
  // The set for an agent at `speed_mps` (>= 0, finite; taken as float32 by the rule
  // above): [K, T, 2], profiles first. Throws InputError for a negative or non-finite
  // speed, an invalid model or profile, or a fixed part whose horizon is not the model's.
  TrajectorySet materialise(double speed_mps) const;

  // The sets of B agents at once: [B, K, T, 2] float32, C order; slice b is
  // materialise(speeds_mps[b]) bit for bit. Each profile is integrated once per speed knot
  // the batch needs (in parallel), not twice per agent. Throws as materialise.
  std::vector<float> materialise_many(std::span<const float> speeds_mps) const;
};

struct DynamicCoverOptions {
  double epsilon_m = 2.0;  // > 0
  // Stop picking profiles when the best one covers fewer new candidates than this (>= 1).
  // 1: pick while any profile helps (the paper's greedy); larger values leave more to the
  // fixed part of a hybrid set.
  std::size_t min_new_candidates = 1;
  std::size_t max_profiles = 0;  // 0: no limit
  DynamicSetModel model;
  bool show_progress = true;

  std::string validate() const;
};

struct DynamicCoverResult {
  std::vector<std::size_t> chosen;    // profile indices, in pick order
  std::vector<std::uint8_t> covered;  // per candidate: covered by a chosen profile
  std::size_t n_covered = 0;
  std::size_t n_candidates = 0;
  std::size_t n_profiles = 0;         // in the grid
  std::uint64_t pairs = 0;            // (profile, candidate) pairs within epsilon
  double table_seconds = 0.0, relation_seconds = 0.0, greedy_seconds = 0.0, seconds = 0.0;
};

// The pruning: the profile table, the profile x candidate relation, then the greedy over
// profiles (repeatedly the profile that covers the most uncovered candidates, ties to the
// lowest profile index, as the fixed cover). `speeds_mps` holds each candidate's present
// speed (>= 0). Throws InputError for invalid options, non-finite or negative speeds and
// non-finite candidates.
DynamicCoverResult prune_profiles(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                  const std::vector<ControlProfile>& profiles,
                                  const DynamicCoverOptions& options);

// Column 0 of STATES [N, 3] (speed, accel, yaw rate), checked: InputError naming `where`
// and the row when a speed is NaN, infinite or negative, or a row's other values are not
// finite.
std::vector<float> speeds_from_states(std::span<const float> states, std::size_t n,
                                      const std::string& where);

// For each candidate, the max point-wise distance to its nearest element of `set`
// materialised at the candidate's speed (an independent check of a cover; infinite when
// the set has no elements): the distances of coverage.hpp's coverage_of_dynamic_set, which
// also gives the nearest elements, the other metrics and the coverage figures.
std::vector<double> nearest_in_dynamic_set(const DynamicSet& set, const TrajectorySet& candidates,
                                           std::span<const float> speeds_mps);

}  // namespace covernet::trajset
