#pragma once
// More candidates from the ones recorded, for sets meant to cover futures of places the
// recordings never saw. Three transforms of a future in the agent frame, each with what
// it does to the agent's present state (speed, accel, yaw rate):
//   - mirror: x -> -x (a left turn becomes a right one); yaw rate negated;
//   - scale by k: every point times k about the agent, the speed (and accel) times k —
//     the same manoeuvre driven k times as fast on a road k times as large, so that the
//     speed bins and curve radii between those recorded are filled in;
//   - rotate by d degrees about the agent: the path leaves at a slightly different angle
//     to the heading (a lane joined at another angle, a heading estimate off by d).
// The variants are every combination {as is, mirrored} x {1, scales...} x {0, rotations...},
// the recorded futures first (variant 0), in that nesting order (mirror slowest).
// Coordinates are computed in double and stored as float32.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct AugmentOptions {
  bool mirror = false;
  std::vector<double> scales;         // each > 0, finite, not 1
  std::vector<double> rotations_deg;  // each finite, |d| <= 45, not 0

  bool empty() const { return !mirror && scales.empty() && rotations_deg.empty(); }
  std::size_t variants() const {
    return (mirror ? 2 : 1) * (1 + scales.size()) * (1 + rotations_deg.size());
  }
  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

struct AugmentedFutures {
  TrajectorySet futures;     // [variants * N, T, 2]
  std::vector<float> states;  // [variants * N, 3]: speed, accel, yaw rate
};

// `states` holds N rows of (speed, accel, yaw rate), as STATES.npy. Throws InputError
// for invalid options, a state count that is not 3 per future, and too many variants
// (more than 2^31 futures out).
AugmentedFutures augment_futures(const TrajectorySet& futures, std::span<const float> states,
                                 const AugmentOptions& options);

// The same for futures with a speed each and nothing else (what every set family is built
// from): the states carried are (speed, 0, 0), so mirrors and rotations keep an agent's
// speed and a scale by k multiplies it by k. Empty options: the inputs as they are.
// Throws as augment_futures, and InputError for a speed count that is not one per future.
struct AugmentedSpeeds {
  TrajectorySet futures;          // [variants * N, T, 2]
  std::vector<float> speeds_mps;  // [variants * N]
};
AugmentedSpeeds augment_with_speeds(const TrajectorySet& futures, std::span<const float> speeds_mps,
                                    const AugmentOptions& options);

}  // namespace covernet::trajset
