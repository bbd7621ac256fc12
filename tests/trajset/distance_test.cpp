#include "covernet/trajset/distance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

TEST(Distance, HandComputedMaxMeanRms) {
  // Point-wise distances 3-4-5 -> 5, 0, and 1 (along x).
  const std::vector<float> a = {0, 0, 0, 0, 0, 0};
  const std::vector<float> b = {3, 4, 0, 0, 1, 0};
  EXPECT_DOUBLE_EQ(trajectory_distance(a, b, Metric::kMax), 5.0);
  EXPECT_DOUBLE_EQ(trajectory_distance(a, b, Metric::kMean), 2.0);
  EXPECT_NEAR(trajectory_distance(a, b, Metric::kRms), std::sqrt(26.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(trajectory_distance(a, a, Metric::kMax), 0.0);
}

TEST(Distance, IsSymmetric) {
  const std::vector<float> a = {0.1f, 2.3f, -1.0f, 4.0f};
  const std::vector<float> b = {1.7f, -0.4f, 2.0f, 2.0f};
  for (Metric m : {Metric::kMax, Metric::kMean, Metric::kRms}) {
    EXPECT_EQ(trajectory_distance(a, b, m), trajectory_distance(b, a, m));
  }
}

TEST(Distance, BoundedStopsOnlyAboveTheBound) {
  const std::vector<float> a = {0, 0, 0, 0, 0, 0};
  const std::vector<float> b = {3, 4, 0, 0, 1, 0};
  for (Metric m : {Metric::kMax, Metric::kMean, Metric::kRms}) {
    const double exact = trajectory_distance(a, b, m);
    EXPECT_EQ(trajectory_distance_bounded(a, b, m, exact), exact);
    EXPECT_EQ(trajectory_distance_bounded(a, b, m, exact + 1.0), exact);
    EXPECT_GT(trajectory_distance_bounded(a, b, m, exact / 2), exact / 2);
  }
}

TEST(Distance, RejectsMismatchedHorizons) {
  const std::vector<float> a = {0, 0, 0, 0};
  const std::vector<float> b = {0, 0};
  EXPECT_THROW(trajectory_distance(a, b, Metric::kMax), InputError);
}

TEST(Distance, ParsesMetricNames) {
  EXPECT_EQ(parse_metric("max"), Metric::kMax);
  EXPECT_EQ(parse_metric("mean"), Metric::kMean);
  EXPECT_EQ(parse_metric("rms"), Metric::kRms);
  EXPECT_EQ(parse_metric("l1"), std::nullopt);
  EXPECT_EQ(metric_name(Metric::kRms), "rms");
}

// squared_tolerance(e) is exactly the set {s : sqrtf(s) <= float(e)}.
TEST(SquaredTolerance, IsTheExactFloat32Boundary) {
  for (double eps : {0.1, 1.0, 2.0, 3.3, 4.0, 8.0, 1e-3}) {
    const float thr = squared_tolerance(eps);
    const float e = static_cast<float>(eps);
    EXPECT_LE(std::sqrt(thr), e) << eps;
    EXPECT_GT(std::sqrt(std::nextafter(thr, INFINITY)), e) << eps;
  }
  EXPECT_THROW(squared_tolerance(0.0), InputError);
  EXPECT_THROW(squared_tolerance(-1.0), InputError);
}

TEST(Within, ComparesInFloat32) {
  EXPECT_TRUE(within(2.0, 2.0));
  EXPECT_FALSE(within(2.0001, 2.0));
  // 0.1 as a double lies just below float(0.1): float32 comparison calls it within.
  EXPECT_TRUE(within(static_cast<double>(0.1f), 0.1));
}

}  // namespace
}  // namespace covernet::trajset
