#pragma once
// The spread of a metric: over training seeds (mean and sample standard deviation of one
// number per run) and over agents (a percentile bootstrap of the mean of per-agent
// values). Torch-free, deterministic for a seed (core/random.hpp), so that a report's
// intervals do not change from one rerun to the next.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace covernet::eval {

struct MeanStd {
  double mean = 0.0;
  double std = 0.0;  // sample standard deviation (n - 1); 0 for a single value
  std::size_t n = 0;
};
// InputError for no values or a non-finite one.
MeanStd mean_and_std(std::span<const double> values);

// The q-quantile (q in [0, 1]) of `values` with linear interpolation between order
// statistics (numpy's default, "linear"): sorted x, h = (n - 1) q, x[floor h] +
// (h - floor h) (x[floor h + 1] - x[floor h]).
double quantile(std::vector<double> values, double q);

struct BootstrapOptions {
  double confidence = 0.95;  // the interval's coverage, in (0, 1)
  int resamples = 2000;      // >= 1
  std::uint64_t seed = 0;
  std::string validate() const;  // "" when usable
};

struct Interval {
  double low = 0.0, high = 0.0;
};

// The percentile bootstrap interval of the mean of `values` (one per agent): `resamples`
// means of n values drawn with replacement, and their (1 - c) / 2 and (1 + c) / 2
// quantiles. InputError for no values, a non-finite one, or bad options.
Interval bootstrap_mean_interval(std::span<const double> values, const BootstrapOptions& options = {});

}  // namespace covernet::eval
