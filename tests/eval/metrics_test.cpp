#include "covernet/eval/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::eval {
namespace {

// The devkit's own hand cases (eval/prediction/tests/test_metrics.py): modes of 5
// points at constant (0, 0), (1, 1), (2, 2), ground truth (0, 1), (2, 3), .. (8, 9).
Trajectory constant(double v) { return Trajectory(5, {v, v}); }
Trajectory devkit_truth() { return {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {8, 9}}; }

Prediction prediction(std::vector<Trajectory> modes, std::vector<double> p) {
  Prediction out;
  out.instance_token = std::string(1, 'i');  // not a literal: GCC 12 -Wrestrict false positive
  out.sample_token = std::string(1, 's');
  out.modes = std::move(modes);
  out.probabilities = std::move(p);
  return out;
}

Prediction devkit_many() { return prediction({constant(0), constant(1), constant(2)}, {0.2, 0.5, 0.3}); }

// Exact values of the devkit's rounded ones.
const double kAde1 = (1 + std::sqrt(5.0) + 5 + std::sqrt(61.0) + std::sqrt(113.0)) / 5;  // 5.33529
const double kAde0 = (1 + std::sqrt(13.0) + std::sqrt(41.0) + std::sqrt(85.0) + std::sqrt(145.0)) / 5;  // 6.45396
const double kAde2 = (std::sqrt(5.0) + 1 + std::sqrt(13.0) + std::sqrt(41.0) + std::sqrt(85.0)) / 5;  // 4.49286
const double kMax0 = std::sqrt(145.0), kMax1 = std::sqrt(113.0), kMax2 = std::sqrt(85.0);

TEST(Distances, DevkitHandCases) {
  const auto p = devkit_many();
  const auto ade = mean_distances(p, devkit_truth());
  EXPECT_NEAR(ade[0], 6.45396, 1e-4);
  EXPECT_NEAR(ade[1], 5.33529, 1e-4);
  EXPECT_NEAR(ade[2], 4.49286, 1e-4);
  EXPECT_DOUBLE_EQ(ade[0], kAde0);
  EXPECT_DOUBLE_EQ(ade[1], kAde1);
  EXPECT_DOUBLE_EQ(ade[2], kAde2);
  const auto mx = max_distances(p, devkit_truth());
  EXPECT_NEAR(mx[0], 12.04159, 1e-4);
  EXPECT_NEAR(mx[1], 10.63014, 1e-4);
  EXPECT_NEAR(mx[2], 9.21954, 1e-4);
  EXPECT_EQ(final_distances(p, devkit_truth()), mx);  // the last point is the farthest here
}

TEST(TopK, DevkitHandCasesForEveryK) {
  const auto p = devkit_many();
  const auto gt = devkit_truth();
  // Ranking 0.5 (mode 1), 0.3 (mode 2), 0.2 (mode 0).
  EXPECT_DOUBLE_EQ(min_ade_k(p, gt, 1), kAde1);
  EXPECT_DOUBLE_EQ(min_ade_k(p, gt, 2), kAde2);
  EXPECT_DOUBLE_EQ(min_ade_k(p, gt, 3), kAde2);
  EXPECT_DOUBLE_EQ(min_fde_k(p, gt, 1), kMax1);
  EXPECT_DOUBLE_EQ(min_fde_k(p, gt, 2), kMax2);
  // Miss at tolerance 10 m: [True, False, False].
  EXPECT_EQ(miss_top_k(p, gt, 1, 10.0), 1.0);
  EXPECT_EQ(miss_top_k(p, gt, 2, 10.0), 0.0);
  EXPECT_EQ(miss_top_k(p, gt, 3, 10.0), 0.0);
  // The devkit's five probability rows of test_miss_rate_top_k_many_batches_and_modes.
  const std::vector<std::vector<double>> probs = {
      {0.2, 0.5, 0.3}, {0.5, 0.3, 0.2}, {0.2, 0.3, 0.5}, {0.3, 0.2, 0.5}, {0.3, 0.5, 0.2}};
  const std::vector<std::vector<double>> expected = {{1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {0, 0, 0}, {1, 1, 0}};
  for (std::size_t b = 0; b < probs.size(); ++b) {
    auto q = devkit_many();
    q.probabilities = probs[b];
    for (std::size_t k = 1; k <= 3; ++k) EXPECT_EQ(miss_top_k(q, gt, k, 10.0), expected[b][k - 1]) << b << " " << k;
  }
  // And its min_fde rows, e.g. [0.3, 0.5, 0.2] -> [10.63014, 10.63014, 9.21954] (the
  // devkit's test expects 10.64014 in the middle within 1e-3).
  auto q = devkit_many();
  q.probabilities = {0.3, 0.5, 0.2};
  EXPECT_DOUBLE_EQ(min_fde_k(q, gt, 2), kMax1);
  EXPECT_DOUBLE_EQ(min_fde_k(q, gt, 3), kMax2);
}

TEST(TopK, FewerModesThanKUsesAllOfThem) {
  // desired_number_of_modes: column min(k, M) - 1.
  const auto p = devkit_many();
  EXPECT_DOUBLE_EQ(min_ade_k(p, devkit_truth(), 5), kAde2);
  EXPECT_DOUBLE_EQ(min_ade_k(p, devkit_truth(), 10), kAde2);
  const auto one = prediction({constant(1)}, {1.0});
  for (std::size_t k : {1, 5, 10, 15}) EXPECT_DOUBLE_EQ(min_ade_k(one, devkit_truth(), k), kAde1);
  EXPECT_EQ(value_at_k({3, 2, 1}, 25), 1);
  EXPECT_THROW(value_at_k({3, 2, 1}, 0), InputError);
}

TEST(TopK, TiesRankTheLaterModeFirst) {
  // Modes 0 and 1 tie at 0.4: the devkit ranks mode 1 first (np.flip(np.argsort)).
  const auto p = prediction({constant(2), constant(0), constant(1)}, {0.4, 0.4, 0.2});
  EXPECT_DOUBLE_EQ(min_ade_k(p, devkit_truth(), 1), kAde0);
  EXPECT_DOUBLE_EQ(min_ade_k(p, devkit_truth(), 2), kAde2);
  EXPECT_EQ(min_over_top_modes({5, 7, 1}, {0.4, 0.4, 0.2}), (std::vector<double>{7, 5, 1}));
}

TEST(MissAndHit, TwoMetreBoundary) {
  // Ground truth along x; one point of the mode exactly 2 m (and 2 m +- 1 mm) away.
  Trajectory gt;
  for (int i = 0; i < 12; ++i) gt.push_back({double(i), 0.0});
  auto at = [&](double d) {
    Trajectory m = gt;
    m[7].y += d;
    return m;
  };
  const auto exact = prediction({at(2.0)}, {1.0});
  EXPECT_EQ(max_distances(exact, gt)[0], 2.0);
  EXPECT_EQ(miss_top_k(exact, gt, 1, 2.0), 1.0);  // devkit: miss when max >= 2 m
  EXPECT_EQ(hit_top_k(exact, gt, 1, 2.0), 1.0);   // paper: hit when max <= 2 m
  const auto inside = prediction({at(1.999)}, {1.0});
  EXPECT_EQ(miss_top_k(inside, gt, 1, 2.0), 0.0);
  EXPECT_EQ(hit_top_k(inside, gt, 1, 2.0), 1.0);
  const auto outside = prediction({at(2.001)}, {1.0});
  EXPECT_EQ(miss_top_k(outside, gt, 1, 2.0), 1.0);
  EXPECT_EQ(hit_top_k(outside, gt, 1, 2.0), 0.0);
  // Top-5 of six modes: the hitting mode is the least probable, so it does not count.
  const auto six = prediction({at(5), at(5), at(5), at(5), at(5), at(0.5)}, {0.2, 0.2, 0.2, 0.2, 0.15, 0.05});
  EXPECT_EQ(hit_top_k(six, gt, 5, 2.0), 0.0);
  EXPECT_EQ(miss_top_k(six, gt, 5, 2.0), 1.0);
  EXPECT_EQ(hit_top_k(six, gt, 6, 2.0), 1.0);
}

TEST(Fde, MostProbableMode) {
  const auto p = devkit_many();
  EXPECT_DOUBLE_EQ(fde_most_probable(p, devkit_truth()), kMax1);
}

TEST(Distances, ShapeMismatchIsAnError) {
  const auto p = prediction({constant(1)}, {1.0});
  EXPECT_THROW(mean_distances(p, Trajectory(4, {0, 0})), InputError);
  EXPECT_THROW(min_over_top_modes({1.0}, {0.5, 0.5}), InputError);
}

}  // namespace
}  // namespace covernet::eval
