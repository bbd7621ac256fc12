#include "covernet/eval/bootstrap.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::eval {
namespace {

TEST(MeanAndStd, IsTheSampleStandardDeviation) {
  // {2, 4, 4, 4, 5, 5, 7, 9}: mean 5, squared deviations sum to 32, 32 / 7.
  const std::vector<double> v = {2, 4, 4, 4, 5, 5, 7, 9};
  const MeanStd m = mean_and_std(v);
  EXPECT_DOUBLE_EQ(m.mean, 5.0);
  EXPECT_DOUBLE_EQ(m.std, std::sqrt(32.0 / 7.0));
  EXPECT_EQ(m.n, 8u);
  const std::vector<double> one = {3.5};
  EXPECT_EQ(mean_and_std(one).std, 0.0);
  EXPECT_THROW(mean_and_std(std::vector<double>{}), InputError);
  EXPECT_THROW(mean_and_std(std::vector<double>{1.0, NAN}), InputError);
}

TEST(Quantile, InterpolatesLinearlyAsNumpy) {
  // numpy.quantile([1, 2, 3, 4], 0.25) = 1.75; 0.5 -> 2.5; 0 and 1 the extremes.
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_THROW(quantile({1.0}, 1.5), InputError);
}

TEST(Bootstrap, AConstantHasAZeroWidthInterval) {
  const std::vector<double> v(10, 2.5);
  const Interval i = bootstrap_mean_interval(v);
  EXPECT_DOUBLE_EQ(i.low, 2.5);
  EXPECT_DOUBLE_EQ(i.high, 2.5);
}

TEST(Bootstrap, MatchesTheExactBootstrapDistribution) {
  // Three agents {1, 2, 3}: the 27 equally likely resamples have sums 3..9 with counts
  // 1, 3, 6, 7, 6, 3, 1. P(mean = 1) = 1/27 > 2.5 %, so the 95 % interval is [1, 3];
  // P(mean <= 4/3) = 4/27 ~ 14.8 % straddles 10 %, so the 80 % interval is [4/3, 8/3].
  // 20000 resamples put the empirical quantiles well inside those bands.
  const std::vector<double> v = {1, 2, 3};
  BootstrapOptions o;
  o.resamples = 20000;
  Interval i = bootstrap_mean_interval(v, o);
  EXPECT_DOUBLE_EQ(i.low, 1.0);
  EXPECT_DOUBLE_EQ(i.high, 3.0);
  o.confidence = 0.8;
  i = bootstrap_mean_interval(v, o);
  EXPECT_DOUBLE_EQ(i.low, 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(i.high, 8.0 / 3.0);
  // The same seed gives the same interval; the interval holds the sample mean.
  EXPECT_EQ(bootstrap_mean_interval(v, o).low, i.low);
  EXPECT_LE(i.low, 2.0);
  EXPECT_GE(i.high, 2.0);
}

TEST(Bootstrap, BadInputIsRefused) {
  BootstrapOptions o;
  o.confidence = 1.0;
  EXPECT_THROW(bootstrap_mean_interval(std::vector<double>{1.0}, o), InputError);
  o = {};
  o.resamples = 0;
  EXPECT_THROW(bootstrap_mean_interval(std::vector<double>{1.0}, o), InputError);
  EXPECT_THROW(bootstrap_mean_interval(std::vector<double>{}), InputError);
}

}  // namespace
}  // namespace covernet::eval
