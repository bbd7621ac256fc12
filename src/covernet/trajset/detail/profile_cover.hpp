#pragma once
// The pruning of dynamic sets (paper §3.3), step by step: which candidates each profile
// covers, then the greedy over profiles. prune_profiles (dynamic_set.hpp) is the whole.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset::detail {

// Which candidates each profile covers: profile p covers candidate c when the
// trajectory p materialises for c's own speed is within epsilon of c (max point-wise
// L2, float32 as distance.hpp). Compressed rows, candidates ascending per profile.
struct CoverRelation {
  std::size_t n_profiles = 0;
  std::size_t n_candidates = 0;
  std::vector<std::uint64_t> offsets;     // n_profiles + 1
  std::vector<std::uint32_t> candidates;  // offsets.back() entries
  double seconds = 0.0;

  std::span<const std::uint32_t> covered_by(std::size_t profile) const {
    return {candidates.data() + offsets[profile], candidates.data() + offsets[profile + 1]};
  }
};

// The P x N relation: the hot loop. Candidates are grouped by speed knot; each
// (profile, knot) pair interpolates once per candidate and tests the last point first,
// then all points four at a time; parallel over profiles (deterministic).
// Throws InputError when sizes disagree (speeds.size() != candidates.size(), horizons
// differ) or epsilon <= 0.
CoverRelation profile_cover_relation(const ProfileTable& table, const TrajectorySet& candidates,
                                     std::span<const float> speeds_mps, double epsilon_m,
                                     bool show_progress = true);

// Greedy cover of the candidates by profiles: repeatedly the profile that covers the most
// uncovered candidates, ties to the lowest profile index (the fixed cover's rule).
// Throws InputError for invalid options.
DynamicCoverResult greedy_profile_cover(const CoverRelation& relation,
                                        const DynamicCoverOptions& options);

}  // namespace covernet::trajset::detail
