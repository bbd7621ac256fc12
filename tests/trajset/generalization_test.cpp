// The held-out protocol: families built from train futures, measured on other futures.

#include "covernet/trajset/generalization.hpp"

#include <gtest/gtest.h>

#include "covernet/core/error.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "dynamic_test_sets.hpp"

namespace covernet::trajset {
namespace {

// Trajectories of 2 points all at x = xs[i]: the max point-wise distance of two is |x_i - x_j|.
TrajectorySet on_a_line(const std::vector<float>& xs) {
  std::vector<float> v;
  for (float x : xs) v.insert(v.end(), {x, 1.0f, x, 2.0f});
  return TrajectorySet(xs.size(), 2, v);
}

GeneralizationOptions quiet(std::vector<std::string> families) {
  GeneralizationOptions o;
  o.families = std::move(families);
  o.show_progress = false;
  return o;
}

TEST(HeldOutCoverage, AFixedSetOnALineByHand) {
  // Train {0, 0.5, 10}, epsilon 1: the greedy cover is {0, 10} (0 and 0.5 each cover
  // both; the tie goes to index 0). Test {0.5, 5, 9.2}: within 1 m: 0.5 (0.5) and 9.2
  // (0.8): 2/3; within 4 m the same; 5 is 5 m from 0 and from 10, so within 5 m all three.
  const TrajectorySet train = on_a_line({0.0f, 0.5f, 10.0f});
  const TrajectorySet test = on_a_line({0.5f, 5.0f, 9.2f});
  GeneralizationOptions o = quiet({"fixed"});
  o.build_epsilons_m = {1.0};
  o.at_m = {1.0, 4.0, 5.0};
  const std::vector<float> train_speeds(3, 1.0f), test_speeds(3, 1.0f);
  const GeneralizationReport r = held_out_coverage(train, train_speeds, test, test_speeds, {}, o);
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].family, "fixed");
  EXPECT_EQ(r.rows[0].elements, 2u);
  EXPECT_EQ(r.rows[0].coverage, (std::vector<double>{2.0 / 3.0, 2.0 / 3.0, 1.0}));
  EXPECT_EQ(r.rows[0].train_coverage, 1.0);
  EXPECT_EQ(r.n_train, 3u);
  EXPECT_EQ(r.n_test, 3u);
}

TEST(HeldOutCoverage, RefinedFixedSetOnALineByHand) {
  // Train {0, 0.5, 10}, epsilon 1: 0 and 0.5 each cover both, the tie goes to index 0,
  // so the cover is {0, 10}. Refined once, 0 moves to the mean of 0 and 0.5, 0.25; 10
  // covers only itself. Test {0.4, 9.2}: 0.4 is 0.15 from 0.25 (0.4 from 0 before), 9.2
  // is 0.8 from 10: within 0.3 m 1/2 (0 before), within 1 m both.
  const TrajectorySet train = on_a_line({0.0f, 0.5f, 10.0f});
  const TrajectorySet test = on_a_line({0.4f, 9.2f});
  GeneralizationOptions o = quiet({"fixed"});
  o.build_epsilons_m = {1.0};
  o.at_m = {0.3, 1.0};
  const std::vector<float> train_speeds(3, 1.0f), test_speeds(2, 1.0f);
  EXPECT_EQ(held_out_coverage(train, train_speeds, test, test_speeds, {}, o).rows[0].coverage,
            (std::vector<double>{0.0, 1.0}));
  o.refine_iterations = 1;
  const GeneralizationReport r = held_out_coverage(train, train_speeds, test, test_speeds, {}, o);
  EXPECT_EQ(r.rows[0].elements, 2u);
  EXPECT_EQ(r.rows[0].coverage, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(r.rows[0].train_coverage, 1.0);  // 0.25, 0.25 and 0 from an element
  o.refine_iterations = 101;
  EXPECT_NE(o.validate().find("refine_iterations = 101: must be <= 100"), std::string::npos);
}

TEST(HeldOutCoverage, EveryFamilyCoversItsOwnTrainFuturesAndMoreElementsCoverMore) {
  const auto train = testing::sampled_with_speeds(800, 3);
  const auto test = testing::sampled_with_speeds(400, 4);  // other futures of the same sampler
  GeneralizationOptions o = quiet({"fixed", "dynamic", "hybrid", "hybrid_profiles_first"});
  o.build_epsilons_m = {4.0, 2.0};  // sorted ascending in the report
  o.at_m = {2.0, 4.0};
  const GeneralizationReport r =
      held_out_coverage(train.futures, train.speeds, test.futures, test.speeds, testing::small_grid(), o);
  ASSERT_EQ(r.rows.size(), 8u);
  for (const GeneralizationRow& row : r.rows) {
    SCOPED_TRACE(row.family + " at " + std::to_string(row.build_epsilon_m));
    ASSERT_EQ(row.coverage.size(), 2u);
    EXPECT_LE(row.coverage[0], row.coverage[1]);  // within 2 m implies within 4 m
    if (row.family != "dynamic") {
      EXPECT_EQ(row.train_coverage, 1.0);  // covers its candidates by construction
    }
    if (row.family == "fixed") {
      EXPECT_EQ(row.elements_dynamic, 0u);
    }
    if (row.family == "dynamic") {
      EXPECT_EQ(row.elements, row.elements_dynamic);
    }
  }
  EXPECT_EQ(r.rows[0].build_epsilon_m, 2.0);
  EXPECT_EQ(r.rows[1].build_epsilon_m, 4.0);
  // The fixed set built at 2 m has more elements than at 4 m and covers more within 2 m.
  EXPECT_GT(r.rows[0].elements, r.rows[1].elements);
  EXPECT_GE(r.rows[0].coverage[0], r.rows[1].coverage[0]);
  // Measured on its own train futures, a fixed set covers all of them within its epsilon.
  const GeneralizationReport self =
      held_out_coverage(train.futures, train.speeds, train.futures, train.speeds, testing::small_grid(), o);
  EXPECT_EQ(self.rows[0].coverage[0], 1.0);  // fixed at 2 m, within 2 m
  EXPECT_EQ(self.rows[5].coverage[1], 1.0);  // hybrid at 4 m, within 4 m
}

// GeneralizationOptions::narrow sees each row's own set, and its answer is the row's.
TEST(HeldOutCoverage, TheNarrowingHookMeasuresEachRowsOwnSet) {
  // The line case above: the fixed cover at 1 m is {0, 10}.
  const TrajectorySet train = on_a_line({0.0f, 0.5f, 10.0f});
  const TrajectorySet test = on_a_line({0.5f, 5.0f, 9.2f});
  GeneralizationOptions o = quiet({"fixed"});
  o.build_epsilons_m = {1.0};
  o.at_m = {1.0};
  std::vector<float> first_x;
  o.narrow = [&](const SpeedConditionedSet& set) {
    EXPECT_EQ(set.bins.size(), 1u);
    const TrajectorySet elements = set.materialise(1.0);
    for (std::size_t k = 0; k < elements.size(); ++k) first_x.push_back(elements.trajectory(k)[0]);
    return NarrowedCoverage{0.5, 1, {0.25}};
  };
  const std::vector<float> train_speeds(3, 1.0f), test_speeds(3, 1.0f);
  const GeneralizationReport r = held_out_coverage(train, train_speeds, test, test_speeds, {}, o);
  EXPECT_EQ(first_x, (std::vector<float>{0.0f, 10.0f}));
  ASSERT_TRUE(r.rows[0].narrowed.has_value());
  EXPECT_EQ(r.rows[0].narrowed->mean_elements, 0.5);
  EXPECT_EQ(r.rows[0].narrowed->coverage, (std::vector<double>{0.25}));
  EXPECT_EQ(r.rows[0].coverage, (std::vector<double>{2.0 / 3.0}));  // the row's own, unchanged
  // Every family hands over its set: the speed-conditioned one with its bins, the hybrid
  // one as one bin holding profiles and fixed elements.
  const auto big = testing::sampled_with_speeds(600, 3);
  const auto other = testing::sampled_with_speeds(200, 4);
  GeneralizationOptions all = quiet({"fixed", "dynamic", "hybrid", "speed_fixed"});
  all.build_epsilons_m = {4.0};
  all.at_m = {2.0};
  all.narrow = [](const SpeedConditionedSet& set) {
    return NarrowedCoverage{static_cast<double>(set.bins.size()), set.max_size(), {}};
  };
  for (const GeneralizationRow& row :
       held_out_coverage(big.futures, big.speeds, other.futures, other.speeds, testing::small_grid(), all).rows) {
    SCOPED_TRACE(row.family);
    ASSERT_TRUE(row.narrowed.has_value());
    EXPECT_EQ(row.narrowed->mean_elements, static_cast<double>(row.bins));
    if (row.family == "speed_fixed") {  // its largest bin, which no test agent may get
      EXPECT_GE(row.narrowed->max_elements, row.elements);
    } else {
      EXPECT_EQ(row.narrowed->max_elements, row.elements);
    }
  }
}

TEST(HeldOutCoverage, TheCandidateCeilingByHand) {
  // Candidates 0 (at 1 m/s) and 3 (at 10 m/s); speed bins [0, 5) and [5, inf), overlap
  // 0.5: bin 0 is built from the candidates in [0, 5.5), only 0. Test futures 0.5 and 2.6,
  // both at 1 m/s. Every candidate: 0.5 m and 0.4 m (from 3) away, both within 1 m. Their
  // bin's candidates: 0.5 m and 2.6 m away, one of two within 1 m, both within 3 m.
  const TrajectorySet train = on_a_line({0.0f, 3.0f});
  const TrajectorySet test = on_a_line({0.5f, 2.6f});
  const std::vector<float> train_speeds{1.0f, 10.0f}, test_speeds{1.0f, 1.0f};
  GeneralizationOptions o = quiet({"fixed"});
  o.build_epsilons_m = {1.0};
  o.at_m = {1.0, 3.0};
  o.speed.edges_mps = {5.0};
  o.speed.min_candidates = 1;
  EXPECT_FALSE(held_out_coverage(train, train_speeds, test, test_speeds, {}, o).ceiling) << "off by default";
  o.candidate_ceiling = true;
  GeneralizationReport r = held_out_coverage(train, train_speeds, test, test_speeds, {}, o);
  ASSERT_TRUE(r.ceiling);
  EXPECT_EQ(r.ceiling->all, (std::vector<double>{1.0, 1.0}));
  EXPECT_EQ(r.ceiling->speed_bin, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(r.ceiling->speed_bins, 2u);
  // An overlap of 5 reaches [0, 10): 10 m/s is still outside (the range is half-open);
  // one of 5.5 takes it in, and the bin's ceiling becomes the whole one.
  o.speed.overlap_mps = 5.0;
  EXPECT_EQ(held_out_coverage(train, train_speeds, test, test_speeds, {}, o).ceiling->speed_bin,
            (std::vector<double>{0.5, 1.0}));
  o.speed.overlap_mps = 5.5;
  EXPECT_EQ(held_out_coverage(train, train_speeds, test, test_speeds, {}, o).ceiling->speed_bin,
            (std::vector<double>{1.0, 1.0}));
}

TEST(HeldOutCoverage, NoUnrefinedSetOfCandidatesCoversMoreThanItsCeiling) {
  const auto train = testing::sampled_with_speeds(600, 5);
  const auto test = testing::sampled_with_speeds(300, 6);
  GeneralizationOptions o = quiet({"fixed", "speed_fixed"});
  o.build_epsilons_m = {0.5, 1.0, 2.0, 4.0};
  o.at_m = {0.5, 1.0, 2.0, 4.0};
  o.speed.edges_mps = {4.0, 8.0};
  o.speed.min_candidates = 50;
  o.augment.mirror = true;
  o.candidate_ceiling = true;
  const GeneralizationReport r =
      held_out_coverage(train.futures, train.speeds, test.futures, test.speeds, testing::small_grid(), o);
  ASSERT_TRUE(r.ceiling);
  for (const GeneralizationRow& row : r.rows) {
    SCOPED_TRACE(row.family + " at " + std::to_string(row.build_epsilon_m));
    const std::vector<double>& bound = row.family == "fixed" ? r.ceiling->all : r.ceiling->speed_bin;
    for (std::size_t i = 0; i < o.at_m.size(); ++i) EXPECT_LE(row.coverage[i], bound[i]) << o.at_m[i];
  }
  for (std::size_t i = 0; i < o.at_m.size(); ++i) {
    EXPECT_LE(r.ceiling->speed_bin[i], r.ceiling->all[i]) << "a bin's candidates are some of all";
  }
  // Measured on its own candidates, the ceiling is complete at any distance.
  const GeneralizationReport self =
      held_out_coverage(train.futures, train.speeds, train.futures, train.speeds, testing::small_grid(), o);
  EXPECT_EQ(self.ceiling->all, (std::vector<double>(4, 1.0)));
  EXPECT_EQ(self.ceiling->speed_bin, (std::vector<double>(4, 1.0)));
}

TEST(HeldOutCoverage, BadInputIsRefusedNamingWhat) {
  const TrajectorySet a = on_a_line({0.0f, 1.0f});
  const std::vector<float> two(2, 1.0f), one(1, 1.0f);
  GeneralizationOptions o = quiet({"fixed", "lstm"});
  EXPECT_NE(o.validate().find("families: 'lstm' is not one of"), std::string::npos) << o.validate();
  EXPECT_THROW(held_out_coverage(a, two, a, two, {}, o), InputError);
  o = quiet({"fixed"});
  o.at_m = {};
  EXPECT_NE(o.validate().find("at_m = []"), std::string::npos);
  o = quiet({"fixed"});
  EXPECT_THROW(held_out_coverage(a, one, a, two, {}, o), InputError);
  const TrajectorySet longer(1, 3, std::vector<float>(6, 0.0f));
  EXPECT_THROW(held_out_coverage(a, two, longer, one, {}, o), InputError);
}

}  // namespace
}  // namespace covernet::trajset
