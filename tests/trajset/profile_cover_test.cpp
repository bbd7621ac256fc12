// The profile x candidate relation and the greedy over profiles, the two steps of
// prune_profiles.

#include "covernet/trajset/detail/profile_cover.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "covernet/trajset/distance.hpp"
#include "dynamic_test_sets.hpp"

namespace covernet::trajset::detail {
namespace {

// A relation by hand: p0 = {0, 1, 2}, p1 = {2, 3, 4}, p2 = {0, 4}, p3 = {}.
CoverRelation hand_relation() {
  CoverRelation r;
  r.n_profiles = 4;
  r.n_candidates = 6;  // candidate 5 is covered by nobody
  r.offsets = {0, 3, 6, 8, 8};
  r.candidates = {0, 1, 2, 2, 3, 4, 0, 4};
  return r;
}

TEST(ProfileCover, GreedyPicksMostUncoveredTiesToLowestIndex) {
  DynamicCoverOptions options;
  const DynamicCoverResult all = greedy_profile_cover(hand_relation(), options);
  // p0 and p1 tie at 3: p0 first; then p1 adds {3, 4}; p2 adds nothing; 5 stays uncovered.
  EXPECT_EQ(all.chosen, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(all.n_covered, 5u);
  EXPECT_EQ(all.covered, (std::vector<std::uint8_t>{1, 1, 1, 1, 1, 0}));
  options.min_new_candidates = 3;  // p1 would add 2: stop
  EXPECT_EQ(greedy_profile_cover(hand_relation(), options).chosen, (std::vector<std::size_t>{0}));
  options.min_new_candidates = 1;
  options.max_profiles = 1;
  EXPECT_EQ(greedy_profile_cover(hand_relation(), options).chosen.size(), 1u);
}

TEST(ProfileCover, RelationMatchesMaterialisationPairByPair) {
  const testing::SampledWithSpeeds c = testing::sampled_with_speeds(200, 11);
  const auto profiles = testing::small_grid();
  DynamicSetModel model;
  const ProfileTable table(model, profiles, c.speeds);
  const CoverRelation relation = profile_cover_relation(table, c.futures, c.speeds, 2.0, false);
  DynamicSet all;
  all.profiles = profiles;
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < c.futures.size(); ++i) {
    const TrajectorySet at = all.materialise(c.speeds[i]);
    for (std::size_t p = 0; p < profiles.size(); ++p) {
      const bool close = within(trajectory_distance(at.trajectory(p), c.futures.trajectory(i), Metric::kMax), 2.0);
      const auto row = relation.covered_by(p);
      const bool listed = std::binary_search(row.begin(), row.end(), static_cast<std::uint32_t>(i));
      ASSERT_EQ(close, listed) << "profile " << p << ", candidate " << i;
      pairs += close;
    }
  }
  EXPECT_EQ(pairs, relation.candidates.size());
  EXPECT_GT(pairs, 0u);
}

}  // namespace
}  // namespace covernet::trajset::detail
