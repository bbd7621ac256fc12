#include "covernet/predict/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "covernet/core/error.hpp"

namespace covernet::predict {

namespace {

std::string record_of(const Prediction& p) { return "prediction " + p.token(); }

double positive_sum(const Prediction& p, const std::string& where) {
  double sum = 0.0;
  for (double q : p.probabilities) sum += q;
  if (!(sum > 0.0) || !std::isfinite(sum)) {
    throw InputError(located(where, record_of(p) + ": probabilities sum to " + std::to_string(sum) +
                                        ", cannot be normalised (need a positive, finite sum)"));
  }
  return sum;
}

}  // namespace

void validate(const Prediction& p, const PredictionChecks& checks, const std::string& where) {
  const std::string rec = record_of(p);
  auto fail = [&](const std::string& what) { throw InputError(located(where, rec + ": " + what)); };
  if (p.instance_token.empty()) fail("empty instance token");
  if (p.sample_token.empty()) fail("empty sample token");
  const std::size_t m = p.modes.size();
  if (m == 0) fail("has no modes (expected [M, T, 2] with M >= 1)");
  if (checks.max_modes != 0 && m > checks.max_modes) {
    fail("has " + std::to_string(m) + " modes, more than the " + std::to_string(checks.max_modes) +
         " allowed");
  }
  if (p.probabilities.size() != m) {
    fail("has " + std::to_string(p.probabilities.size()) + " probabilities for " + std::to_string(m) +
         " modes (need one per mode)");
  }
  const std::size_t t = p.modes.front().size();
  if (t == 0) fail("mode 0 has no points");
  if (checks.timesteps != 0 && t != checks.timesteps) {
    fail("mode 0 has " + std::to_string(t) + " points, expected " + std::to_string(checks.timesteps) +
         " (T of the ground truth)");
  }
  for (std::size_t i = 0; i < m; ++i) {
    if (p.modes[i].size() != t) {
      fail("mode " + std::to_string(i) + " has " + std::to_string(p.modes[i].size()) +
           " points, mode 0 has " + std::to_string(t));
    }
    for (std::size_t j = 0; j < t; ++j) {
      const geometry::Vec2 v = p.modes[i][j];
      if (!std::isfinite(v.x) || !std::isfinite(v.y)) {
        fail("mode " + std::to_string(i) + ", point " + std::to_string(j) + " is not finite (" +
             std::to_string(v.x) + ", " + std::to_string(v.y) + ")");
      }
    }
  }
  for (std::size_t i = 0; i < m; ++i) {
    const double q = p.probabilities[i];
    if (!std::isfinite(q)) fail("probability " + std::to_string(i) + " is not finite");
    if (q < 0.0) fail("probability " + std::to_string(i) + " is negative (" + std::to_string(q) + ")");
  }
  positive_sum(p, where);
}

std::vector<double> normalized_probabilities(const Prediction& p) {
  const double sum = positive_sum(p, "");
  std::vector<double> out(p.probabilities);
  for (double& q : out) q /= sum;
  return out;
}

std::vector<std::size_t> modes_by_probability(const std::vector<double>& probabilities) {
  // Stable ascending sort (numpy's small-array argsort), then reversed: ties put the
  // later index first.
  std::vector<std::size_t> order(probabilities.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return probabilities[a] < probabilities[b];
  });
  std::reverse(order.begin(), order.end());
  return order;
}

Prediction keep_most_probable(const Prediction& p, std::size_t k) {
  if (p.probabilities.size() != p.modes.size()) {
    throw InputError(record_of(p) + ": " + std::to_string(p.probabilities.size()) +
                     " probabilities for " + std::to_string(p.modes.size()) + " modes");
  }
  const std::vector<std::size_t> order = modes_by_probability(p.probabilities);
  const std::size_t n = std::min(k, order.size());
  // Kept in their original order, so that ranking the result ranks ties as ranking the
  // input did.
  std::vector<std::size_t> kept(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n));
  std::sort(kept.begin(), kept.end());
  Prediction out;
  out.instance_token = p.instance_token;
  out.sample_token = p.sample_token;
  double sum = 0.0;
  for (std::size_t i : kept) {
    out.modes.push_back(p.modes[i]);
    out.probabilities.push_back(p.probabilities[i]);
    sum += p.probabilities[i];
  }
  if (!(sum > 0.0) || !std::isfinite(sum)) {
    throw InputError(record_of(p) + ": the " + std::to_string(n) +
                     " most probable modes have probability sum " + std::to_string(sum) +
                     ", cannot be renormalised");
  }
  for (double& q : out.probabilities) q /= sum;
  return out;
}

}  // namespace covernet::predict
