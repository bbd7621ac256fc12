#include "covernet/model/matching.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::model {
namespace {

using trajset::Metric;

// [1, T, 2] from a list of points.
torch::Tensor traj(std::initializer_list<std::pair<float, float>> pts) {
  std::vector<float> v;
  for (auto [x, y] : pts) v.push_back(x), v.push_back(y);
  return torch::tensor(v).reshape({1, static_cast<std::int64_t>(pts.size()), 2});
}

// Ground truth (1, 2), (3, 4); three candidates whose point-wise distances to it are
//   A: (0, 3)     mean 1.5  max 3    rms sqrt(4.5) = 2.121
//   B: (2, 2)     mean 2    max 2    rms 2
//   C: (1.6, 2.2) mean 1.9  max 2.2  rms sqrt(3.7) = 1.924
// so each metric picks a different one.
struct ThreeWay {
  torch::Tensor set = torch::cat({traj({{1, 2}, {6, 4}}), traj({{3, 2}, {3, 6}}), traj({{2.6f, 2}, {3, 6.2f}})});
  torch::Tensor gt = traj({{1, 2}, {3, 4}});
};

TEST(ClosestElements, EachMetricPicksItsOwnNearest) {
  const ThreeWay w;
  EXPECT_EQ(closest_elements(w.set, w.gt, Metric::kMean).item<std::int64_t>(), 0);
  EXPECT_EQ(closest_elements(w.set, w.gt, Metric::kMax).item<std::int64_t>(), 1);
  EXPECT_EQ(closest_elements(w.set, w.gt, Metric::kRms).item<std::int64_t>(), 2);
}

TEST(ClosestElements, PerSampleSetsAndTiesToTheLowestIndex) {
  const ThreeWay w;
    const auto reversed = w.set.flip({0});
  const auto duplicated = torch::cat({w.set.narrow(0, 1, 2), w.set.narrow(0, 0, 1), w.set.narrow(0, 0, 1)});
  // [2, 4, 2, 2]: sample 0 [C, B, A, C], sample 1 [B, C, A, A].
  const auto per_sample = torch::stack({torch::cat({reversed, reversed.narrow(0, 0, 1)}), duplicated});
  const auto gts = torch::cat({w.gt, w.gt});
  const auto best = closest_elements(per_sample, gts, Metric::kMean);
  EXPECT_EQ(best[0].item<std::int64_t>(), 2);  // A is last of the reversed set
  EXPECT_EQ(best[1].item<std::int64_t>(), 2);  // A at 2 and 3: the lower index
  const auto best_max = closest_elements(per_sample, gts, Metric::kMax);
  EXPECT_EQ(best_max[0].item<std::int64_t>(), 1);  // B in the middle
  EXPECT_EQ(best_max[1].item<std::int64_t>(), 0);
}

TEST(MtpAngle, DevkitConventions) {
  const std::vector<float> ref = {0, 5, 0, 10};
  auto angle = [&](float x, float y) {
    const std::vector<float> other = {99, 99, x, y};  // only the last point counts
    return last_point_angle_deg(ref.data(), other.data(), 2);
  };
  EXPECT_NEAR(angle(10, 10), 45.0, 1e-9);
  EXPECT_NEAR(angle(0, 3), 0.0, 1e-6);
  EXPECT_NEAR(angle(-1, 0), 90.0, 1e-9);
  EXPECT_NEAR(angle(0, -4), 180.0 - 1e-5, 1e-9);  // 180 is returned as 180 - EPSILON
  EXPECT_EQ(angle(0, 0), 0.0);                      // zero norm: angle 0
  EXPECT_NEAR(angle(std::nanf(""), 1), 180.0 - 1e-5, 1e-12);
  // A point 3 degrees off +y.
  const double r = 3.0 * M_PI / 180.0;
  EXPECT_NEAR(angle(static_cast<float>(10 * std::sin(r)), static_cast<float>(10 * std::cos(r))), 3.0, 1e-5);
}

// Modes ending at an angle from the ground truth's last point, the rest of the points
// placed to give chosen mean distances.
torch::Tensor mode_at(double angle_deg, float first_point_offset) {
  const double r = angle_deg * M_PI / 180.0;
  return traj({{first_point_offset, 5}, {static_cast<float>(10 * std::sin(r)), static_cast<float>(10 * std::cos(r))}});
}

TEST(MtpBestModes, AmongModesWithinTheThresholdTheNearest) {
  const auto gt = traj({{0, 5}, {0, 10}});
  // mode 0: 4 deg, first point 1 m off; mode 1: 0 deg, 3 m off; mode 2: 6 deg (outside),
  // first point exact; mode 3: 4.9 deg, 0.5 m off. Mean distances (last point: 10*2 sin(a/2)):
  // m0 (1 + 0.698)/2 = 0.849; m1 (3 + 0)/2 = 1.5; m3 (0.5 + 0.855)/2 = 0.678 -> mode 3.
  const auto modes = torch::cat({mode_at(4, 1), mode_at(0, 3), mode_at(6, 0), mode_at(4.9, 0.5)}).unsqueeze(0);
  EXPECT_EQ(mtp_best_modes(modes, gt, 5.0).item<std::int64_t>(), 3);
  // A 4.5 degree threshold leaves modes 0 and 1: mode 0.
  EXPECT_EQ(mtp_best_modes(modes, gt, 4.5).item<std::int64_t>(), 0);
  // Threshold 0: only mode 1 (exactly aligned).
  EXPECT_EQ(mtp_best_modes(modes, gt, 0.0).item<std::int64_t>(), 1);
}

TEST(MtpBestModes, UniformRandomPickWhenNoneIsWithinTheThreshold) {
  const std::int64_t m = 3, n = 3000;
  // Every mode points backwards: no angle under 5 degrees for any sample.
  const auto one = torch::cat({mode_at(90, 0), mode_at(120, 0), mode_at(170, 0)});
  const auto modes = one.unsqueeze(0).expand({n, m, 2, 2}).contiguous();
  const auto gt = traj({{0, 5}, {0, 10}}).expand({n, 2, 2}).contiguous();

  // With a generator: the draws are that generator's randint(m) in order.
  auto gen = at::make_generator<at::CPUGeneratorImpl>(/*seed=*/42);
  const auto picks = mtp_best_modes(modes, gt, 5.0, gen);
  auto again = at::make_generator<at::CPUGeneratorImpl>(42);
  for (std::int64_t b = 0; b < 20; ++b) {
    EXPECT_EQ(picks[b].item<std::int64_t>(), at::randint(m, {1}, again, at::TensorOptions().dtype(at::kLong)).item<std::int64_t>());
  }
  // Uniform: each mode about n/3 times (binomial sd ~26).
  for (std::int64_t k = 0; k < m; ++k) {
    const auto count = picks.eq(k).sum().item<std::int64_t>();
    EXPECT_NEAR(static_cast<double>(count), n / 3.0, 130.0) << "mode " << k;
  }
  // Without one: libtorch's default generator, reproducible by torch::manual_seed.
  torch::manual_seed(7);
  const auto a = mtp_best_modes(modes.narrow(0, 0, 50), gt.narrow(0, 0, 50), 5.0);
  torch::manual_seed(7);
  const auto b = mtp_best_modes(modes.narrow(0, 0, 50), gt.narrow(0, 0, 50), 5.0);
  EXPECT_TRUE(torch::equal(a, b));
  EXPECT_LT(a.min().item<std::int64_t>(), a.max().item<std::int64_t>());  // not all the same
}

TEST(Loss, CrossEntropyPlusSmoothL1ByHand) {
  // logits (0, ln 3): p = (1/4, 3/4). Best mode 0: CE = ln 4.
  const auto logits = torch::tensor({0.0f, std::log(3.0f)}).reshape({1, 2});
  // Mode 0 differs from the ground truth by 0.5 and 2 in its coordinates (others 0):
  // smooth L1 (beta 1): 0.5 * 0.5^2 = 0.125 and 2 - 0.5 = 1.5; mean over 4 = 0.40625.
  const auto gt = traj({{1, 2}, {3, 4}});
  const auto mode0 = traj({{1.5f, 2}, {3, 6}});
  const auto mode1 = traj({{100, 100}, {100, 100}});
  const auto trajectories = torch::cat({mode0, mode1}).unsqueeze(0);  // [1, 2, 2, 2]
  const auto best = torch::tensor({std::int64_t{0}});
  const double alpha = 2.0;
  const auto loss = classification_regression_loss(logits, trajectories, best, gt, alpha);
  EXPECT_NEAR(loss.item<double>(), std::log(4.0) + alpha * 0.40625, 1e-6);
  // Batch of two: the mean of the two samples' losses.
  const auto logits2 = torch::cat({logits, torch::tensor({0.0f, 0.0f}).reshape({1, 2})});
  const auto traj2 = torch::cat({trajectories, torch::cat({mode1, mode0}).unsqueeze(0)});
  const auto best2 = torch::tensor({std::int64_t{0}, std::int64_t{1}});
  const auto loss2 = classification_regression_loss(logits2, traj2, best2, torch::cat({gt, gt}), alpha);
  const double second = std::log(2.0) + alpha * 0.40625;
  EXPECT_NEAR(loss2.item<double>(), 0.5 * (std::log(4.0) + alpha * 0.40625 + second), 1e-6);
}

TEST(CheckFuture, RefusesNaNAndWrongShapes) {
  const auto ok = torch::zeros({2, 12, 2});
  EXPECT_NO_THROW(check_future(ok, 2, 12, "batch"));
  EXPECT_THROW(check_future(torch::zeros({2, 11, 2}), 2, 12, "batch"), InputError);
  EXPECT_THROW(check_future(torch::zeros({3, 12, 2}), 2, 12, "batch"), InputError);
  auto bad = ok.clone();
  bad[1][5][0] = std::nanf("");
  EXPECT_THROW(check_future(bad, 2, 12, "batch"), InputError);
}

}  // namespace
}  // namespace covernet::model
