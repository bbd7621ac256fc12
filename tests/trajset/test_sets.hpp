#pragma once
// Small trajectory sets for the trajset tests.

#include <random>
#include <vector>

#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset::testing {

// Trajectories of one point each, at (x, 0): distances are |x_i - x_j| exactly.
inline TrajectorySet points_on_a_line(const std::vector<float>& xs) {
  std::vector<float> xy;
  for (float x : xs) {
    xy.push_back(x);
    xy.push_back(0.0f);
  }
  return TrajectorySet(xs.size(), 1, std::move(xy));
}

inline TrajectorySet sampled(std::size_t n, std::uint64_t seed) {
  CandidateSamplerOptions options;
  options.count = n;
  options.seed = seed;
  return sample_candidates(options).futures;
}

}  // namespace covernet::trajset::testing
