#include "covernet/eval/bootstrap.hpp"

#include <algorithm>
#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/core/random.hpp"

namespace covernet::eval {

namespace {

void check_values(std::span<const double> values, const char* what) {
  if (values.empty()) throw InputError(std::string(what) + ": no values");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw InputError(std::string(what) + ": value " + std::to_string(i) + " is not finite");
    }
  }
}

}  // namespace

MeanStd mean_and_std(std::span<const double> values) {
  check_values(values, "mean_and_std");
  MeanStd out;
  out.n = values.size();
  double sum = 0.0;
  for (double v : values) sum += v;
  out.mean = sum / static_cast<double>(out.n);
  if (out.n > 1) {
    double squares = 0.0;
    for (double v : values) squares += (v - out.mean) * (v - out.mean);
    out.std = std::sqrt(squares / static_cast<double>(out.n - 1));
  }
  return out;
}

double quantile(std::vector<double> values, double q) {
  check_values(values, "quantile");
  if (!(q >= 0.0 && q <= 1.0)) throw InputError("quantile: q = " + std::to_string(q) + " must be in [0, 1]");
  std::sort(values.begin(), values.end());
  const double h = static_cast<double>(values.size() - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= values.size()) return values.back();
  return values[lo] + (h - static_cast<double>(lo)) * (values[lo + 1] - values[lo]);
}

std::string BootstrapOptions::validate() const {
  if (!(confidence > 0.0 && confidence < 1.0)) return "confidence = " + std::to_string(confidence) + ": must be in (0, 1)";
  if (resamples < 1) return "resamples = " + std::to_string(resamples) + ": must be >= 1";
  return "";
}

Interval bootstrap_mean_interval(std::span<const double> values, const BootstrapOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) throw InputError("BootstrapOptions." + p);
  check_values(values, "bootstrap_mean_interval");
  const int n = static_cast<int>(values.size());
  Random random(options.seed);
  std::vector<double> means(static_cast<std::size_t>(options.resamples));
  for (double& mean : means) {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += values[static_cast<std::size_t>(random.integer(0, n - 1))];
    mean = sum / n;
  }
  const double tail = (1.0 - options.confidence) / 2.0;
  return {quantile(means, tail), quantile(means, 1.0 - tail)};
}

}  // namespace covernet::eval
