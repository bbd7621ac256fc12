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

struct JointPick {
  bool profile = false;
  std::size_t id = 0;  // profile index, or candidate index of a fixed element
  bool operator==(const JointPick&) const = default;
};

struct JointCoverResult {
  std::vector<JointPick> picks;       // every chosen element, in pick order
  std::vector<std::size_t> profiles;  // chosen profile indices, in pick order
  std::vector<std::size_t> fixed;     // chosen candidate indices, in pick order
  // Per candidate: the first chosen element (in pick order) covering it is a profile.
  std::vector<std::uint8_t> covered_by_profiles;
  std::size_t dropped = 0;  // picks drop_redundant_picks removed
  double seconds = 0.0;
};

// Covers every candidate (`relation` and `index` over the same candidates, at the same
// epsilon). Ties: a profile before a fixed element, then the lowest index (the fixed
// cover's rule), so the result is deterministic. A profile is eligible while fewer than
// options.max_profiles (0: no limit) are chosen and it covers at least
// options.min_new_candidates uncovered candidates, as in greedy_profile_cover.
JointCoverResult joint_greedy_cover(const CoverRelation& relation, const NeighborIndex& index,
                                    const DynamicCoverOptions& options);

// Reverse delete: walks the picks from the last to the first and drops each one whose
// every candidate is also covered by another pick still kept. The result still covers
// every candidate and no pick left is redundant. A greedy's early picks can become
// redundant once later ones cover their candidates between them; the last pick never is.
// Updates profiles, fixed, covered_by_profiles and dropped.
void drop_redundant_picks(const CoverRelation& relation, const NeighborIndex& index, JointCoverResult& result);

}  // namespace covernet::trajset::detail
