#include "covernet/eval/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::eval {

namespace {

void check_shapes(const Prediction& p, const Trajectory& gt) {
  if (p.modes.empty()) throw InputError("prediction " + p.token() + " has no modes");
  if (p.probabilities.size() != p.modes.size()) {
    throw InputError("prediction " + p.token() + " has " + std::to_string(p.probabilities.size()) +
                     " probabilities for " + std::to_string(p.modes.size()) + " modes");
  }
  for (std::size_t m = 0; m < p.modes.size(); ++m) {
    if (p.modes[m].size() != gt.size() || gt.empty()) {
      throw InputError("prediction " + p.token() + ": mode " + std::to_string(m) + " has " +
                       std::to_string(p.modes[m].size()) + " points, the ground truth has " +
                       std::to_string(gt.size()));
    }
  }
}

// Point-wise distances, as numpy's norm over the last axis: sqrt(dx^2 + dy^2).
double distance(geometry::Vec2 a, geometry::Vec2 b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return std::sqrt(dx * dx + dy * dy);
}

// numpy's pairwise summation (the add.reduce of np.mean over a contiguous axis), so that
// ADE agrees with the devkit to the last bit: a plain loop below 8 values, eight
// interleaved partial sums up to 128, halves beyond.
double numpy_sum(const double* a, std::size_t n) {
  if (n < 8) {
    double res = 0.0;
    for (std::size_t i = 0; i < n; ++i) res += a[i];
    return res;
  }
  if (n <= 128) {
    double r[8];
    for (std::size_t j = 0; j < 8; ++j) r[j] = a[j];
    std::size_t i = 8;
    for (; i < n - (n % 8); i += 8) {
      for (std::size_t j = 0; j < 8; ++j) r[j] += a[i + j];
    }
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
  }
  std::size_t n2 = n / 2;
  n2 -= n2 % 8;
  return numpy_sum(a, n2) + numpy_sum(a + n2, n - n2);
}

}  // namespace

std::vector<double> mean_distances(const Prediction& p, const Trajectory& gt) {
  check_shapes(p, gt);
  std::vector<double> out;
  std::vector<double> d(gt.size());
  for (const auto& mode : p.modes) {
    for (std::size_t t = 0; t < gt.size(); ++t) d[t] = distance(mode[t], gt[t]);
    out.push_back(numpy_sum(d.data(), d.size()) / static_cast<double>(gt.size()));
  }
  return out;
}

std::vector<double> max_distances(const Prediction& p, const Trajectory& gt) {
  check_shapes(p, gt);
  std::vector<double> out;
  for (const auto& mode : p.modes) {
    double worst = 0.0;
    for (std::size_t t = 0; t < gt.size(); ++t) worst = std::max(worst, distance(mode[t], gt[t]));
    out.push_back(worst);
  }
  return out;
}

std::vector<double> final_distances(const Prediction& p, const Trajectory& gt) {
  check_shapes(p, gt);
  std::vector<double> out;
  for (const auto& mode : p.modes) out.push_back(distance(mode.back(), gt.back()));
  return out;
}

std::vector<double> min_over_top_modes(const std::vector<double>& per_mode,
                                       const std::vector<double>& probabilities) {
  if (per_mode.size() != probabilities.size()) {
    throw InputError(std::to_string(per_mode.size()) + " metric values for " +
                     std::to_string(probabilities.size()) + " probabilities");
  }
  const auto order = predict::modes_by_probability(probabilities);
  std::vector<double> out;
  out.reserve(order.size());
  for (std::size_t j = 0; j < order.size(); ++j) {
    const double v = per_mode[order[j]];
    out.push_back(j == 0 ? v : std::min(out.back(), v));
  }
  return out;
}

double value_at_k(const std::vector<double>& top, std::size_t k) {
  if (k == 0) throw InputError("k must be at least 1");
  if (top.empty()) throw InputError("no modes to take the top " + std::to_string(k) + " of");
  return top[std::min(k, top.size()) - 1];
}

double min_ade_k(const Prediction& p, const Trajectory& gt, std::size_t k) {
  return value_at_k(min_over_top_modes(mean_distances(p, gt), p.probabilities), k);
}

double min_fde_k(const Prediction& p, const Trajectory& gt, std::size_t k) {
  return value_at_k(min_over_top_modes(final_distances(p, gt), p.probabilities), k);
}

double miss_top_k(const Prediction& p, const Trajectory& gt, std::size_t k, double tolerance_m) {
  std::vector<double> miss;
  for (double d : max_distances(p, gt)) miss.push_back(d >= tolerance_m ? 1.0 : 0.0);
  return value_at_k(min_over_top_modes(miss, p.probabilities), k);
}

double hit_top_k(const Prediction& p, const Trajectory& gt, std::size_t k, double distance_m) {
  const double best = value_at_k(min_over_top_modes(max_distances(p, gt), p.probabilities), k);
  return best <= distance_m ? 1.0 : 0.0;
}

double fde_most_probable(const Prediction& p, const Trajectory& gt) { return min_fde_k(p, gt, 1); }

}  // namespace covernet::eval
