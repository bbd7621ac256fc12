#pragma once
// Candidates with their speeds and a small profile grid, for the dynamic and hybrid
// set tests.

#include <vector>

#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/dynamic_set.hpp"

namespace covernet::trajset::testing {

struct SampledWithSpeeds {
  TrajectorySet futures;
  std::vector<float> speeds;
};

inline SampledWithSpeeds sampled_with_speeds(std::size_t n, std::uint64_t seed) {
  CandidateSamplerOptions options;
  options.count = n;
  options.seed = seed;
  SampledCandidates s = sample_candidates(options);
  return {std::move(s.futures), speeds_from_states(s.states, n, "states")};
}

// Lateral -4..4 and longitudinal -4..3 m/s^2 in steps of 0.5: 17 x 15 profiles.
inline std::vector<ControlProfile> small_grid() {
  ControlGridOptions grid;
  grid.lateral_accel_mps2 = {-4.0, 4.0, 0.5};
  grid.longitudinal_accel_mps2 = {-4.0, 3.0, 0.5};
  return make_control_profiles(grid);
}

}  // namespace covernet::trajset::testing
