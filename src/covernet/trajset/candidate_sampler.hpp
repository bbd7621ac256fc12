#pragma once
// Plausible vehicle futures in the agent frame, for building and benchmarking sets
// before (or without) real data: a vehicle at some speed does one manoeuvre — keep
// lane, follow a curve, turn left or right at an intersection, change lanes, brake to a
// stop, or start from rest — integrated with unicycle kinematics at a fine step and
// sampled at the output rate. Bounded like real driving: |a| <= 4 m/s^2, lateral
// acceleration <= 4 m/s^2, speed never negative.
//
// Deterministic for a seed on every platform (own distributions over mt19937_64).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct CandidateSamplerOptions {
  std::size_t count = 20000;
  std::uint64_t seed = 0;
  std::size_t horizon = 12;  // points after the present
  double dt_s = 0.5;         // between output points (nuScenes: 2 Hz)

  std::string validate() const;  // empty when valid
};

struct SampledCandidates {
  TrajectorySet futures;  // [N, T, 2], agent frame, +y forward
  // [N, 3] at the present: speed (m/s), longitudinal acceleration (m/s^2), yaw rate
  // (rad/s) — the layout of STATES.npy.
  std::vector<float> states;
};

SampledCandidates sample_candidates(const CandidateSamplerOptions& options);

}  // namespace covernet::trajset
