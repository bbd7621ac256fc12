#pragma once
// The joint greedy hybrid cover: every pick is whichever element covers the most
// uncovered candidates, a control profile (covering each candidate from its own speed,
// profile_cover.hpp's relation) or a fixed element (a candidate itself, covering the
// candidates within epsilon, neighbor_index.hpp). The paper's hybrid picks profiles first
// and covers what they leave with fixed elements; picking jointly lets a fixed element
// win where it covers more than any remaining profile, and a profile win late where it
// still covers more than any single fixed trajectory.

#include <cstddef>
#include <vector>

#include "covernet/trajset/detail/neighbor_index.hpp"
#include "covernet/trajset/detail/profile_cover.hpp"

namespace covernet::trajset::detail {

struct JointCoverResult {
  std::vector<std::size_t> profiles;  // chosen profile indices, in pick order
  std::vector<std::size_t> fixed;     // chosen candidate indices, in pick order
  std::vector<std::uint8_t> covered_by_profiles;  // per candidate: covered by a chosen profile
  double seconds = 0.0;
};

// Covers every candidate (`relation` and `index` over the same candidates, at the same
// epsilon). Ties: a profile before a fixed element, then the lowest index (the fixed
// cover's rule), so the result is deterministic. A profile is eligible while fewer than
// options.max_profiles (0: no limit) are chosen and it covers at least
// options.min_new_candidates uncovered candidates, as in greedy_profile_cover.
JointCoverResult joint_greedy_cover(const CoverRelation& relation, const NeighborIndex& index,
                                    const DynamicCoverOptions& options);

}  // namespace covernet::trajset::detail
