#include "covernet/trajset/fixed_cover.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/set_io.hpp"
#include "test_sets.hpp"

namespace covernet::trajset {
namespace {

FixedCoverResult cover(const TrajectorySet& set, double eps) {
  FixedCoverOptions options;
  options.epsilon_m = eps;
  options.show_progress = false;
  return greedy_cover(set, options);
}

TEST(FixedCover, HandComputedOnPointsOnALine) {
  // Points 0, 1, 2, 3, 10 at epsilon 1. Counts: 2, 3, 3, 2, 1. Pick 1 (tie with 2 goes
  // to the lower index): covers 0, 1, 2. Uncovered 3 and 10; candidates 2 and 3 both
  // cover 3 -> pick 2 (already covered itself, as the reference allows). Then 10.
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  EXPECT_EQ(cover(set, 1.0).chosen, (std::vector<std::size_t>{1, 2, 4}));
  // At epsilon 2: counts 3, 4, 4, 3, 1 -> pick 1 (covers 0..3), then 4.
  EXPECT_EQ(cover(set, 2.0).chosen, (std::vector<std::size_t>{1, 4}));
  // At epsilon 0.5 nothing covers anything else: every point, in index order.
  EXPECT_EQ(cover(set, 0.5).chosen, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
}

TEST(FixedCover, MinGainStopsWhenThePicksCoverTooFewNewCandidates) {
  // Points 0, 1, 2, 3, 10 at epsilon 1: picks 1 (covers 3 new), 2 (covers 1 new: 3),
  // 4 (1 new: 10). With min_gain 2 only the first pick is kept; with 3, still it.
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  FixedCoverOptions options;
  options.epsilon_m = 1.0;
  options.show_progress = false;
  options.min_gain = 2;
  EXPECT_EQ(greedy_cover(set, options).chosen, (std::vector<std::size_t>{1}));
  options.min_gain = 3;
  EXPECT_EQ(greedy_cover(set, options).chosen, (std::vector<std::size_t>{1}));
  options.min_gain = 4;  // no candidate covers 4
  EXPECT_TRUE(greedy_cover(set, options).chosen.empty());
  options.min_gain = 0;
  EXPECT_NE(options.validate().find("min_gain"), std::string::npos);
  options.min_gain = 2;
  options.randomized = true;
  EXPECT_NE(options.validate().find("deterministic greedy only"), std::string::npos);
}

TEST(FixedCover, HandComputedTwoPointTrajectories) {
  // Max point-wise distance decides: a and b agree at t=0 but are 3 m apart at t=1.
  const TrajectorySet set(3, 2, {0, 0, 0, 0,    // a
                                 0, 0, 3, 0,    // b
                                 0, 1, 1.5, 0});  // c: 1 from both at t=0, 1.5 at t=1
  EXPECT_EQ(cover(set, 1.5).chosen, (std::vector<std::size_t>{2}));
  EXPECT_EQ(cover(set, 1.4).chosen, (std::vector<std::size_t>{0, 1, 2}));
}

TEST(FixedCover, UncoveredOnlyFollowsThePapersWording) {
  // Points 0, 1, 2, 3, 10 at epsilon 1: after picking 1, candidate 2 is covered, so the
  // paper's variant takes 3 (covering itself) where the reference takes 2.
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  FixedCoverOptions options;
  options.epsilon_m = 1.0;
  options.uncovered_only = true;
  options.show_progress = false;
  EXPECT_EQ(greedy_cover(set, options).chosen, (std::vector<std::size_t>{1, 3, 4}));
}

TEST(FixedCover, UncoveredOnlySetsAreSparserThanEpsilon) {
  const TrajectorySet set = testing::sampled(3000, 6);
  for (bool randomized : {false, true}) {
    FixedCoverOptions options;
    options.epsilon_m = 2.0;
    options.uncovered_only = true;
    options.randomized = randomized;
    options.show_progress = false;
    const TrajectorySet chosen = set.subset(greedy_cover(set, options).chosen);
    const Nearest self = nearest_elements(chosen, set, Metric::kMax, false);
    EXPECT_EQ(coverage_at(self, {2.0}), std::vector<double>{1.0});
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      for (std::size_t j = i + 1; j < chosen.size(); ++j) {
        ASSERT_FALSE(within(trajectory_distance(chosen.trajectory(i), chosen.trajectory(j), Metric::kMax), 2.0))
            << randomized << " " << i << " " << j;
      }
    }
  }
}

TEST(FixedCover, CountsNeighbourPairs) {
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  EXPECT_EQ(cover(set, 1.0).neighbor_pairs, 11u);  // 2 + 3 + 3 + 2 + 1
}

// The numpy reference (shared/bench/setcover_ref.py), transcribed: the full coverage
// matrix in float32, argmax with the lowest index on ties, incremental counts.
std::vector<std::size_t> matrix_greedy(const TrajectorySet& c, double eps) {
  const std::size_t n = c.size();
  const float e = static_cast<float>(eps);
  std::vector<std::uint8_t> m(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      float worst = 0.0f;
      for (std::size_t t = 0; t < c.horizon(); ++t) {
        const float dx = c.trajectory(i)[2 * t] - c.trajectory(j)[2 * t];
        const float dy = c.trajectory(i)[2 * t + 1] - c.trajectory(j)[2 * t + 1];
        worst = std::max(worst, std::sqrt(dx * dx + dy * dy));
      }
      m[i * n + j] = worst <= e;
    }
  }
  std::vector<std::uint8_t> uncovered(n, 1);
  std::vector<long> counts(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) counts[i] += m[i * n + j];
  std::vector<std::size_t> chosen;
  while (std::find(uncovered.begin(), uncovered.end(), 1) != uncovered.end()) {
    const std::size_t j = static_cast<std::size_t>(std::max_element(counts.begin(), counts.end()) - counts.begin());
    chosen.push_back(j);
    for (std::size_t i = 0; i < n; ++i) {
      if (m[j * n + i] && uncovered[i]) {
        uncovered[i] = 0;
        for (std::size_t k = 0; k < n; ++k) counts[k] -= m[k * n + i];
      }
    }
  }
  return chosen;
}

TEST(FixedCover, EqualsTheMatrixReferenceOnThousandsOfFutures) {
  const TrajectorySet set = testing::sampled(3000, 11);
  for (double eps : {1.0, 2.0, 4.0, 8.0}) {
    EXPECT_EQ(cover(set, eps).chosen, matrix_greedy(set, eps)) << "epsilon " << eps;
  }
}

// The real numpy reference, run on the same file, when python3 with numpy is here.
TEST(FixedCover, EqualsTheNumpyReferenceScript) {
  const auto script = covernet::testing::shared_data() / ".." / "bench" / "setcover_ref.py";
  if (!std::filesystem::exists(script)) GTEST_SKIP() << "reference absent: " << script;
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy not installed (scripts/install-deps installs it)";
  }
  const auto dir = covernet::testing::temp_dir("numpy_ref");
  const TrajectorySet set = testing::sampled(2500, 5);
  write_trajectory_set_npy(dir / "c.npy", set);
  for (double eps : {2.0, 4.0}) {
    const std::string cmd = "/usr/bin/python3 " + script.string() + " " + (dir / "c.npy").string() +
                            " " + std::to_string(eps) + " " + (dir / "ref.npy").string() + " >/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    write_trajectory_set_npy(dir / "ours.npy", set.subset(cover(set, eps).chosen));
    EXPECT_EQ(io::read_file(dir / "ours.npy"), io::read_file(dir / "ref.npy")) << "epsilon " << eps;
  }
  std::filesystem::remove_all(dir);
}

TEST(FixedCover, CoversEveryCandidate) {
  const TrajectorySet set = testing::sampled(2000, 3);
  const FixedCoverResult result = cover(set, 2.0);
  const Nearest nearest = nearest_elements(set.subset(result.chosen), set, Metric::kMax, false);
  EXPECT_EQ(coverage_at(nearest, {2.0}), std::vector<double>{1.0});
  // Greedy never picks a candidate that adds nothing: fewer picks than candidates.
  EXPECT_LT(result.chosen.size(), set.size());
}

TEST(FixedCover, RandomizedIsSeededAndCovers) {
  const TrajectorySet set = testing::sampled(2000, 3);
  FixedCoverOptions options;
  options.epsilon_m = 2.0;
  options.randomized = true;
  options.show_progress = false;
  options.seed = 1;
  const auto a = greedy_cover(set, options).chosen;
  const auto b = greedy_cover(set, options).chosen;
  options.seed = 2;
  const auto c = greedy_cover(set, options).chosen;
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (const auto* bag : {&a, &c}) {
    const Nearest nearest = nearest_elements(set.subset(*bag), set, Metric::kMax, false);
    EXPECT_EQ(coverage_at(nearest, {2.0}), std::vector<double>{1.0});
  }
  // More repeats can only shrink the kept bag (the first bag is the one-repeat bag).
  options.seed = 1;
  options.repeats = 4;
  EXPECT_LE(greedy_cover(set, options).chosen.size(), a.size());
}

TEST(FixedCover, RandomizedPicksOnlyUsefulCandidates) {
  // Weights are uncovered counts: once 0..3 are covered, 10 is the only choice left.
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  FixedCoverOptions options;
  options.epsilon_m = 3.0;
  options.randomized = true;
  options.show_progress = false;
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    options.seed = seed;
    const auto chosen = greedy_cover(set, options).chosen;
    ASSERT_EQ(chosen.size(), 2u) << seed;
    EXPECT_TRUE(std::count(chosen.begin(), chosen.end(), 4u) == 1) << seed;
  }
}

TEST(FixedCover, RejectsBadOptionsAndNaN) {
  const TrajectorySet set = testing::points_on_a_line({0, 1});
  FixedCoverOptions options;
  options.epsilon_m = 0.0;
  EXPECT_THROW(greedy_cover(set, options), InputError);
  options.epsilon_m = -1.0;
  EXPECT_THROW(greedy_cover(set, options), InputError);
  options.epsilon_m = 1.0;
  options.repeats = 0;
  EXPECT_THROW(greedy_cover(set, options), InputError);
  options.repeats = 1;
  EXPECT_THROW(greedy_cover(testing::points_on_a_line({0, NAN}), options), InputError);
}

TEST(FixedCover, OptionMessagesNameFieldValueAndRule) {
  FixedCoverOptions options;
  EXPECT_EQ(options.validate(), "");
  options.epsilon_m = -1.0;
  EXPECT_EQ(options.validate(), "epsilon_m = -1: must be > 0 and finite");
  options.epsilon_m = 2.0;
  options.repeats = 0;
  EXPECT_EQ(options.validate(), "repeats = 0: must be >= 1");
  try {
    greedy_cover(testing::points_on_a_line({0, 1}), options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "FixedCoverOptions: repeats = 0: must be >= 1");
  }
}

SizedCoverResult of_size(const TrajectorySet& set, std::size_t max_size, FixedCoverOptions options = {}) {
  options.show_progress = false;
  return greedy_cover_of_size(set, max_size, options);
}

// Points 0, 1, .., 9: the greedy cover has 10 elements below epsilon 1, {1, 4, 7, 8} in
// [1, 2) (as HandComputedOnPointsOnALine: 1 covers 0..2, 4 covers 3..5, 7 covers 6..8,
// then 8 is the lowest index covering 9), {2, 7} in [2, 5) at 2, and {4} from 5 on (4
// is the lowest index within 5 of both ends).
TEST(FixedCoverOfSize, HandComputedOnTenPointsOnALine) {
  const TrajectorySet line = testing::points_on_a_line({0, 1, 2, 3, 4, 5, 6, 7, 8, 9});
  // 1 element: 1, 2, 4 do not fit, 8 does; bisection in [4, 8]: 6, 5 fit, 4.5 .. 4.97 do
  // not; it stops at hi = 5 (5 - 4.97 <= 1% of 5).
  SizedCoverResult r = of_size(line, 1);
  EXPECT_EQ(r.chosen, (std::vector<std::size_t>{4}));
  EXPECT_EQ(r.epsilon_m, 5.0);
  // 2 and 3 elements: 1 m does not fit, 2 m does; nothing below 2 m fits.
  for (std::size_t k : {2u, 3u}) {
    r = of_size(line, k);
    EXPECT_EQ(r.chosen, (std::vector<std::size_t>{2, 7})) << k;
    EXPECT_EQ(r.epsilon_m, 2.0) << k;
  }
  // 4 and 9 elements: 1 m fits (lo = 0), every epsilon below 1 m gives 10.
  for (std::size_t k : {4u, 9u}) {
    r = of_size(line, k);
    EXPECT_EQ(r.chosen, (std::vector<std::size_t>{1, 4, 7, 8})) << k;
    EXPECT_EQ(r.epsilon_m, 1.0) << k;
  }
  // max_size >= n: every epsilon fits; each point alone, epsilon 0.
  for (std::size_t k : {10u, 11u}) {
    r = of_size(line, k);
    EXPECT_EQ(r.chosen, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9})) << k;
    EXPECT_EQ(r.epsilon_m, 0.0) << k;
  }
  // The other options pass through: picks among uncovered candidates only end with 9.
  FixedCoverOptions uncovered;
  uncovered.uncovered_only = true;
  uncovered.epsilon_m = -1.0;  // ignored
  EXPECT_EQ(of_size(line, 4, uncovered).chosen, (std::vector<std::size_t>{1, 4, 7, 9}));
}

TEST(FixedCoverOfSize, BisectsToOnePercentAsTheExperimentDid) {
  // Points 1.1 m apart: 2 elements from about 2.2 m. Epsilons tried: 1, 2, 4 (fits), then
  // 3, 2.5, 2.25 (fit), 2.125, 2.1875 (do not), 2.21875, 2.203125 (fit): 2.203125 - 2.1875
  // <= 1% of 2.203125.
  std::vector<float> xs;
  for (int i = 0; i < 10; ++i) xs.push_back(1.1f * static_cast<float>(i));
  const SizedCoverResult r = of_size(testing::points_on_a_line(xs), 2);
  EXPECT_EQ(r.chosen.size(), 2u);
  EXPECT_EQ(r.epsilon_m, 2.203125);
}

TEST(FixedCoverOfSize, EdgeCases) {
  // Duplicates cover each other at every epsilon: the cover that merges only identical
  // candidates, epsilon 0.
  SizedCoverResult r = of_size(testing::points_on_a_line({0, 0, 5}), 2);
  EXPECT_EQ(r.chosen, (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(r.epsilon_m, 0.0);
  // Beyond the 256 m the doubling stops at: the cover at 256 m, too large.
  r = of_size(testing::points_on_a_line({0, 1000}), 1);
  EXPECT_EQ(r.chosen, (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(r.epsilon_m, 256.0);
  EXPECT_TRUE(of_size(TrajectorySet(0, 12, {}), 3).chosen.empty());
  EXPECT_THROW(of_size(testing::points_on_a_line({0, 1}), 0), InputError);
  FixedCoverOptions bad;
  bad.repeats = 0;
  EXPECT_THROW(of_size(testing::points_on_a_line({0, 1}), 1, bad), InputError);
  EXPECT_THROW(of_size(testing::points_on_a_line({0, NAN}), 1), InputError);
}

TEST(FixedCover, EmptyCandidatesGiveAnEmptySet) {
  EXPECT_TRUE(cover(TrajectorySet(0, 12, {}), 2.0).chosen.empty());
}

}  // namespace
}  // namespace covernet::trajset
