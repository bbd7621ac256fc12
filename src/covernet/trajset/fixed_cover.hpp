#pragma once
// Fixed trajectory sets by greedy set cover, the paper's "bagging" (§3.2, appendix):
// from candidate trajectories K', repeatedly pick the candidate that covers the most
// not-yet-covered candidates, where a covers b when their max point-wise L2 distance is
// <= epsilon, until every candidate is covered. The chosen candidates are the set K.
//
// Deterministic variant: ties break to the lowest candidate index, so the result equals
// the numpy reference (shared/bench/setcover_ref.py) — which may pick an already
// covered candidate when it covers the most uncovered ones. With `uncovered_only`, picks
// are restricted to uncovered candidates as the paper's text words it ("consider as
// candidates those trajectories that have not yet been covered"); then no two elements
// of the set are within epsilon of each other, as in the published sets.
// Randomized variant (appendix): each pick is a random candidate with probability
// proportional to the number of uncovered candidates it covers; repeated `repeats`
// times, keeping the smallest bag (the first of equal size).
//
// Cost: no pair matrix. Each candidate's neighbours are enumerated through a
// NeighborIndex twice (once to count, once when it gets covered), so memory is O(N)
// and time O(N * neighbours-per-query), spread over all cores.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct FixedCoverOptions {
  double epsilon_m = 2.0;   // tolerance of the max point-wise L2 distance, > 0
  bool uncovered_only = false;  // pick only not-yet-covered candidates (paper's wording)
  bool randomized = false;  // the appendix's weighted random variant
  std::uint64_t seed = 0;   // randomized only
  int repeats = 1;          // randomized only: bags drawn, smallest kept; >= 1
  bool show_progress = true;  // a progress line on stderr for long covers

  // Empty when valid; otherwise a message naming the field, its value and the rule.
  std::string validate() const;
};

struct FixedCoverResult {
  std::vector<std::size_t> chosen;  // candidate indices in pick order
  std::size_t n_candidates = 0;
  std::uint64_t neighbor_pairs = 0;  // sum over candidates of |within epsilon| (self included)
  double seconds = 0.0;
};

// Throws std::invalid_argument for invalid options and InputError for candidates with
// non-finite values (named by index).
FixedCoverResult greedy_cover(const TrajectorySet& candidates, const FixedCoverOptions& options);

}  // namespace covernet::trajset
