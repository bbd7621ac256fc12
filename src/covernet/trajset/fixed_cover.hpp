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
// Cost: no pair matrix. Each candidate's neighbours are enumerated through a k-d tree
// over a few key points (detail/neighbor_index.hpp) twice (once to count, once when it gets covered), so memory is O(N)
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
  // Deterministic greedy only: stop when the best pick would cover fewer than this many
  // uncovered candidates (1: cover everything, the paper's rule). A partial cover: its
  // last picks, each covering a stray future or two, are the ones least likely to cover
  // futures the candidates never held, so a set meant to generalize can drop them.
  std::size_t min_gain = 1;

  // Empty when valid; otherwise a message naming the field, its value and the rule.
  std::string validate() const;
};

struct FixedCoverResult {
  std::vector<std::size_t> chosen;  // candidate indices in pick order
  std::size_t n_candidates = 0;
  std::uint64_t neighbor_pairs = 0;  // sum over candidates of |within epsilon| (self included)
  double seconds = 0.0;
};

// Throws InputError for invalid options and for candidates with non-finite values (named
// by index).
FixedCoverResult greedy_cover(const TrajectorySet& candidates, const FixedCoverOptions& options);

struct SizedCoverResult {
  std::vector<std::size_t> chosen;  // candidate indices in pick order: greedy_cover at epsilon_m
  double epsilon_m = 0.0;
};

// The greedy cover with at most `max_size` (>= 1) elements, at the smallest epsilon (to
// 1%) that gives one, found by bisection: epsilon starts at 1 m and doubles until the
// cover fits or epsilon reaches 200 m (so 256 m at most); then, between the last epsilon
// that did not fit (lo, 0 when 1 m fits) and the first that did (hi), it bisects until
// hi - lo <= 1% of hi. `chosen` is the cover at hi and `epsilon_m` is hi. The search
// takes cover sizes to fall as epsilon grows, which greedy covers do nearly but not
// strictly. Edge cases: when 256 m does not fit either, the cover at 256 m is returned
// (more than max_size elements); when every epsilon fits (max_size >= the number of
// distinct candidates, as when max_size >= candidates.size()), the result is the cover in
// which only identical candidates cover each other, with epsilon_m = 0.
// options.epsilon_m is ignored; the other options apply to every cover. Throws
// InputError for max_size = 0, invalid options and non-finite candidates.
SizedCoverResult greedy_cover_of_size(const TrajectorySet& candidates, std::size_t max_size,
                                      FixedCoverOptions options);

}  // namespace covernet::trajset
