// The joint greedy on hand-built cases: a relation written out by hand and candidates on
// a line, where every pick can be worked out on paper.

#include "covernet/trajset/detail/joint_cover.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "covernet/trajset/fixed_cover.hpp"

namespace covernet::trajset::detail {
namespace {

// Trajectories of 2 points all at x = xs[i] (y = 1, 2): the max point-wise distance of
// two is |x_i - x_j|.
TrajectorySet on_a_line(const std::vector<float>& xs) {
  std::vector<float> v;
  for (float x : xs) v.insert(v.end(), {x, 1.0f, x, 2.0f});
  return TrajectorySet(xs.size(), 2, v);
}

// The relation of profiles given by the candidates each covers.
CoverRelation relation_of(std::size_t n_candidates, const std::vector<std::vector<std::uint32_t>>& covers) {
  CoverRelation r;
  r.n_profiles = covers.size();
  r.n_candidates = n_candidates;
  r.offsets.push_back(0);
  for (const auto& c : covers) {
    r.candidates.insert(r.candidates.end(), c.begin(), c.end());
    r.offsets.push_back(r.candidates.size());
  }
  return r;
}

DynamicCoverOptions quiet() {
  DynamicCoverOptions o;
  o.show_progress = false;
  return o;
}

TEST(JointGreedyCover, BeatsProfilesFirstWhereAFixedElementCoversMore) {
  // Candidates at x = 0, 0.5, 1, 3, 3.5, 4, 10 (indices 0..6), epsilon 1 m: fixed element
  // 1 (x = 0.5) covers {0, 1, 2}, element 4 (x = 3.5) covers {3, 4, 5}.
  const TrajectorySet c = on_a_line({0.0f, 0.5f, 1.0f, 3.0f, 3.5f, 4.0f, 10.0f});
  const NeighborIndex index(c, 1.0);
  // Profile 0 covers {0, 3, 6}, profile 1 covers {2}.
  const CoverRelation relation = relation_of(7, {{0, 3, 6}, {2}});
  // Jointly: profile 0 (3, ties to a profile); then elements 0 and 1 each cover the
  // uncovered {1, 2} (2, more than profile 1's 1): element 0 (lowest index); then elements
  // 3 and 4 each cover {4, 5}: element 3. 3 elements.
  const JointCoverResult joint = joint_greedy_cover(relation, index, quiet());
  EXPECT_EQ(joint.profiles, (std::vector<std::size_t>{0}));
  EXPECT_EQ(joint.fixed, (std::vector<std::size_t>{0, 3}));
  EXPECT_EQ(joint.covered_by_profiles, (std::vector<std::uint8_t>{1, 0, 0, 1, 0, 0, 1}));
  // Profiles first (the paper's order): profiles 0 and 1 (each covers someone new), then a
  // fixed cover of {1, 4, 5}: x = 0.5 and one of 3.5 / 4: 2 + 2 = 4 elements.
  FixedCoverOptions fixed;
  fixed.epsilon_m = 1.0;
  fixed.show_progress = false;
  EXPECT_EQ(greedy_cover(on_a_line({0.5f, 3.5f, 4.0f}), fixed).chosen.size() + 2, 4u);
}

TEST(JointGreedyCover, WithoutUsefulProfilesItIsTheFixedCover) {
  const TrajectorySet c = on_a_line({0.0f, 0.4f, 2.0f, 2.2f, 2.4f, 7.0f, 7.5f, 9.0f});
  for (double eps : {0.5, 1.0, 3.0}) {
    const NeighborIndex index(c, eps);
    const JointCoverResult joint = joint_greedy_cover(relation_of(8, {{}, {}}), index, quiet());
    FixedCoverOptions fixed;
    fixed.epsilon_m = eps;
    fixed.show_progress = false;
    EXPECT_TRUE(joint.profiles.empty());
    EXPECT_EQ(joint.fixed, greedy_cover(c, fixed).chosen) << "epsilon " << eps;
  }
}

TEST(JointGreedyCover, ProfilesWinTiesAndTheLimitsOfTheProfileGreedyHold) {
  const TrajectorySet c = on_a_line({0.0f, 5.0f, 10.0f, 15.0f});  // no two within 1 m
  const NeighborIndex index(c, 1.0);
  const CoverRelation relation = relation_of(4, {{0}, {1, 2}, {3}});
  // Profile 1 covers 2; then profile 0 and 2 tie with the fixed elements (1 each): profiles
  // win ties, lowest index first.
  JointCoverResult joint = joint_greedy_cover(relation, index, quiet());
  EXPECT_EQ(joint.profiles, (std::vector<std::size_t>{1, 0, 2}));
  EXPECT_TRUE(joint.fixed.empty());
  DynamicCoverOptions limited = quiet();
  limited.max_profiles = 1;
  joint = joint_greedy_cover(relation, index, limited);
  EXPECT_EQ(joint.profiles, (std::vector<std::size_t>{1}));
  EXPECT_EQ(joint.fixed, (std::vector<std::size_t>{0, 3}));
  DynamicCoverOptions picky = quiet();
  picky.min_new_candidates = 2;  // only profile 1 ever covers two new candidates
  joint = joint_greedy_cover(relation, index, picky);
  EXPECT_EQ(joint.profiles, (std::vector<std::size_t>{1}));
  EXPECT_EQ(joint.fixed, (std::vector<std::size_t>{0, 3}));
}

TEST(DropRedundantPicks, DropsAnEarlyFixedPickThatTwoLaterProfilesCover) {
  // Candidates at x = 0, 0.2, 0.4, 0.6, 10, 20, epsilon 0.5 m: element 1 (x = 0.2) covers
  // {0, 1, 2, 3}, more than any profile. Profile 0 covers {0, 1, 4}, profile 1 {2, 3, 5}.
  const TrajectorySet c = on_a_line({0.0f, 0.2f, 0.4f, 0.6f, 10.0f, 20.0f});
  const NeighborIndex index(c, 0.5);
  const CoverRelation relation = relation_of(6, {{0, 1, 4}, {2, 3, 5}});
  // The greedy: element 1 (4 > 3); then each profile covers one new candidate, as do the
  // fixed elements 4 and 5, and profiles win ties: profile 0, profile 1. 3 picks.
  JointCoverResult joint = joint_greedy_cover(relation, index, quiet());
  EXPECT_EQ(joint.picks, (std::vector<JointPick>{{false, 1}, {true, 0}, {true, 1}}));
  // The profiles cover {0, 1} and {2, 3} between them: element 1 is redundant.
  drop_redundant_picks(relation, index, joint);
  EXPECT_EQ(joint.picks, (std::vector<JointPick>{{true, 0}, {true, 1}}));
  EXPECT_EQ(joint.profiles, (std::vector<std::size_t>{0, 1}));
  EXPECT_TRUE(joint.fixed.empty());
  EXPECT_EQ(joint.dropped, 1u);
  EXPECT_EQ(joint.covered_by_profiles, (std::vector<std::uint8_t>(6, 1)));
}

TEST(DropRedundantPicks, KeepsEveryPickOfAnIrredundantCover) {
  // BeatsProfilesFirst's case: profile 0, element 0, element 3; each covers a candidate no
  // other covers (6, 1 and 4), so nothing is dropped.
  const TrajectorySet c = on_a_line({0.0f, 0.5f, 1.0f, 3.0f, 3.5f, 4.0f, 10.0f});
  const NeighborIndex index(c, 1.0);
  const CoverRelation relation = relation_of(7, {{0, 3, 6}, {2}});
  JointCoverResult joint = joint_greedy_cover(relation, index, quiet());
  const JointCoverResult before = joint;
  drop_redundant_picks(relation, index, joint);
  EXPECT_EQ(joint.picks, before.picks);
  EXPECT_EQ(joint.covered_by_profiles, before.covered_by_profiles);
  EXPECT_EQ(joint.dropped, 0u);
}

TEST(DropRedundantPicks, LeavesACoverWithNoRedundantPickOnRandomCases) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> x(0.0f, 20.0f);
  std::uniform_int_distribution<std::uint32_t> size(0, 12);
  std::size_t dropped = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const std::size_t n = 60;
    std::vector<float> xs(n);
    for (float& v : xs) v = x(rng);
    const TrajectorySet c = on_a_line(xs);
    const NeighborIndex index(c, 0.7);
    std::vector<std::vector<std::uint32_t>> covers(15);
    std::uniform_int_distribution<std::uint32_t> any(0, n - 1);
    for (auto& cover : covers) {
      for (std::uint32_t k = size(rng); k > 0; --k) cover.push_back(any(rng));
      std::sort(cover.begin(), cover.end());
      cover.erase(std::unique(cover.begin(), cover.end()), cover.end());
    }
    const CoverRelation relation = relation_of(n, covers);
    JointCoverResult joint = joint_greedy_cover(relation, index, quiet());
    const std::size_t greedy_size = joint.picks.size();
    drop_redundant_picks(relation, index, joint);
    EXPECT_EQ(joint.picks.size() + joint.dropped, greedy_size);
    dropped += joint.dropped;
    EXPECT_EQ(joint.profiles.size() + joint.fixed.size(), joint.picks.size());
    // How many kept picks cover each candidate, from the definitions (|x_i - x_j| <= 0.7).
    std::vector<int> times(n, 0);
    auto covered_by = [&](const JointPick& p) {
      std::vector<std::uint32_t> out;
      if (p.profile) return covers[p.id];
      for (std::uint32_t j = 0; j < n; ++j) {
        if (std::abs(xs[j] - xs[p.id]) <= 0.7f) out.push_back(j);
      }
      return out;
    };
    for (const JointPick& p : joint.picks) {
      for (std::uint32_t j : covered_by(p)) ++times[j];
    }
    for (std::size_t j = 0; j < n; ++j) EXPECT_GE(times[j], 1) << "trial " << trial << ", candidate " << j;
    for (const JointPick& p : joint.picks) {
      bool unique = false;
      for (std::uint32_t j : covered_by(p)) unique = unique || times[j] == 1;
      EXPECT_TRUE(unique) << "trial " << trial << ": a kept pick is redundant";
    }
  }
  EXPECT_GT(dropped, 0u) << "no trial left the greedy anything to drop: the check above tested nothing";
}

}  // namespace
}  // namespace covernet::trajset::detail
