#pragma once
// Dynamic and hybrid sets on disk: one small JSON file, so that a model (or a numpy
// user) can materialise the set later for any agent state.
//
//   {
//     "format": "covernet.dynamic_set", "version": 1,
//     "kind": "dynamic" | "hybrid",
//     "epsilon_m": 2.0,
//     "model": {"name": "kinematic_bicycle", "integration": "rk4",
//               "wheelbase_m": 2.8, "dt_s": 0.5, "horizon": 12, "step_s": 0.05,
//               "max_steer_rad": 0.0, "lateral_speed_floor_mps": 1.0,
//               "speed_knots_per_octave": 64},
//     "profiles": [{"steering": "lateral_accel",            // or "steer_angle"
//                   "segments": [{"until_s": 6.0, "lateral_accel_mps2": 0.5,  // or "steer_rad"
//                                 "accel_mps2": -1.0}]}, ...],
//     "fixed": [[[x, y], ... T points], ... F trajectories]   // agent frame, metres
//   }
//
// Element k < P of the materialised set is profile k (dynamic_set.hpp says how it is
// materialised); element P + j is fixed trajectory j. Fixed values are float32 values
// written as exact decimals of their doubles, so a read gives back the same floats.

#include <filesystem>

#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"

namespace covernet::trajset {

// Atomic (temporary file, then rename).
void write_dynamic_set(const std::filesystem::path& path, const DynamicSet& set);

// Strict: InputError naming the file and the field at fault for anything malformed
// (missing or mistyped fields, unknown kind, invalid model or profile, ragged or
// non-finite fixed trajectories, a horizon that disagrees with the model).
DynamicSet read_dynamic_set(const std::filesystem::path& path);

// Speed-conditioned sets (speed_conditioned_set.hpp):
//
//   {
//     "format": "covernet.speed_conditioned_set", "version": 1,
//     "family": "fixed" | "hybrid", "epsilon_m": 2.0, "overlap_mps": 0.5,
//     "edges_mps": [e0, e1, ...],        // interior edges: bins [0,e0), [e0,e1), ..., [e_last, inf)
//     "bins": [{dynamic set document as above}, ...]   // edges + 1 of them, in speed order
//   }
//
// Atomic; InputError naming the file when `set` is invalid.
void write_speed_conditioned_set(const std::filesystem::path& path, const SpeedConditionedSet& set);

// Reads either format: a covernet.dynamic_set file comes back as one bin, so that every
// consumer of speed-dependent sets reads through here. Strict as read_dynamic_set, with
// fields inside a bin named from the top ("bins[2].profiles[0].steering").
SpeedConditionedSet read_speed_conditioned_set(const std::filesystem::path& path);

}  // namespace covernet::trajset
