#include "covernet/trajset/coverage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/fixed_cover.hpp"

namespace covernet::trajset {

namespace {

// Lowers (best, best_k) to the nearest of `count` elements stored one after another at
// `elements` (as many floats each as `query`), numbered from `first_index`; strict <
// keeps the lowest index among equals.
void search_nearest(std::span<const float> query, const float* elements, std::size_t count,
                    std::size_t first_index, Metric metric, double& best, std::size_t& best_k) {
  const std::size_t stride = query.size();
  for (std::size_t k = 0; k < count; ++k) {
    const double d = trajectory_distance_bounded(query, {elements + k * stride, stride}, metric, best);
    if (d < best) {
      best = d;
      best_k = first_index + k;
    }
  }
}

}  // namespace

Nearest nearest_elements(const TrajectorySet& set, const TrajectorySet& trajectories,
                         Metric metric, bool show_progress) {
  if (set.empty()) throw InputError("nearest_elements: empty trajectory set");
  if (set.horizon() != trajectories.horizon() && !trajectories.empty()) {
    throw InputError("nearest_elements: set has " + std::to_string(set.horizon()) +
                     " points per trajectory, trajectories have " + std::to_string(trajectories.horizon()));
  }
  const std::size_t n = trajectories.size();
  Nearest out;
  out.distance_m.assign(n, std::numeric_limits<double>::infinity());
  out.element.assign(n, 0);
  Progress progress("coverage: nearest elements", n, show_progress);
  constexpr std::size_t kChunk = 4096;
  for (std::size_t begin = 0; begin < n; begin += kChunk) {
    const auto end = static_cast<std::ptrdiff_t>(std::min(n, begin + kChunk));
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t i = static_cast<std::ptrdiff_t>(begin); i < end; ++i) {
      const auto query = trajectories.trajectory(static_cast<std::size_t>(i));
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_k = 0;
      search_nearest(query, set.data(), set.size(), 0, metric, best, best_k);
      out.distance_m[static_cast<std::size_t>(i)] = best;
      out.element[static_cast<std::size_t>(i)] = best_k;
    }
    progress.update(static_cast<std::uint64_t>(end));
  }
  return out;
}

std::vector<double> coverage_at(std::span<const double> nearest_distance_m,
                                const std::vector<double>& epsilons_m) {
  std::vector<double> out;
  out.reserve(epsilons_m.size());
  const std::size_t n = nearest_distance_m.size();
  for (double eps : epsilons_m) {
    const auto covered = std::count_if(nearest_distance_m.begin(), nearest_distance_m.end(),
                                       [&](double d) { return within(d, eps); });
    out.push_back(n == 0 ? 0.0 : static_cast<double>(covered) / static_cast<double>(n));
  }
  return out;
}

std::vector<double> coverage_at(const Nearest& nearest, const std::vector<double>& epsilons_m) {
  return coverage_at(std::span<const double>(nearest.distance_m), epsilons_m);
}

double quantile_linear(std::span<const double> sorted_values, double q) {
  if (sorted_values.empty()) throw InputError("quantile_linear: no values");
  if (!(q >= 0.0 && q <= 1.0)) {
    throw InputError("quantile_linear: " + detail::invalid_field("q", q, "must be in [0, 1]"));
  }
  if (!std::is_sorted(sorted_values.begin(), sorted_values.end())) {
    throw InputError("quantile_linear: values are not sorted ascending");
  }
  const std::size_t last = sorted_values.size() - 1;
  const double h = static_cast<double>(last) * q;
  if (h >= static_cast<double>(last)) return sorted_values[last];
  const double below = std::floor(h), g = h - below;
  const auto i = static_cast<std::size_t>(below);
  const double a = sorted_values[i], b = sorted_values[i + 1], diff = b - a;
  return g >= 0.5 ? b - diff * (1.0 - g) : a + diff * g;
}

DistanceSummary summarise_distances(std::span<const double> distances_m) {
  DistanceSummary s;
  s.count = distances_m.size();
  if (s.count == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.min_m = s.p10_m = s.p50_m = s.p90_m = s.p95_m = s.p99_m = s.max_m = s.mean_m = nan;
    return s;
  }
  std::vector<double> sorted(distances_m.begin(), distances_m.end());
  std::sort(sorted.begin(), sorted.end());
  s.min_m = sorted.front();
  s.max_m = sorted.back();
  s.p10_m = quantile_linear(sorted, 0.1);
  s.p50_m = quantile_linear(sorted, 0.5);
  s.p90_m = quantile_linear(sorted, 0.9);
  s.p95_m = quantile_linear(sorted, 0.95);
  s.p99_m = quantile_linear(sorted, 0.99);
  s.mean_m = std::accumulate(distances_m.begin(), distances_m.end(), 0.0) / static_cast<double>(s.count);
  return s;
}

StateCoverage coverage_of_dynamic_set(const DynamicSet& set, const TrajectorySet& trajectories,
                                      std::span<const float> speeds_mps,
                                      const std::vector<double>& epsilons_m, Metric metric,
                                      bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = trajectories.size();
  if (speeds_mps.size() != n) {
    throw InputError("coverage_of_dynamic_set: " + std::to_string(speeds_mps.size()) + " speeds for " +
                     std::to_string(n) + " trajectories");
  }
  detail::check_speeds(speeds_mps, "trajectory");
  set.materialise_many({});  // the model, the profiles and the fixed part, checked once
  if (set.size() == 0) throw InputError("coverage_of_dynamic_set: the set has no elements");
  if (n > 0 && trajectories.horizon() != set.horizon()) {
    throw InputError("coverage_of_dynamic_set: the set has " + std::to_string(set.horizon()) +
                     " points per trajectory, the trajectories " + std::to_string(trajectories.horizon()));
  }
  trajectories.check_finite("trajectories");

  StateCoverage out;
  out.nearest.distance_m.assign(n, std::numeric_limits<double>::infinity());
  out.nearest.element.assign(n, 0);
  // In speed order, a batch of trajectories needs few speed knots; only the profiles are
  // materialised per trajectory (the fixed part is the same at every speed).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return speeds_mps[a] < speeds_mps[b]; });
  DynamicSet profiles_only;
  profiles_only.model = set.model;
  profiles_only.profiles = set.profiles;
  const std::size_t stride = 2 * set.horizon(), n_profiles = set.profiles.size();
  constexpr std::size_t kBatchFloats = std::size_t{16} << 20;  // 64 MiB of profile trajectories
  const std::size_t batch = n_profiles == 0 ? std::max<std::size_t>(n, 1)
                                            : std::clamp<std::size_t>(kBatchFloats / (n_profiles * stride), 1, 4096);
  Progress progress("coverage: nearest elements at each speed", n, show_progress);
  std::vector<float> batch_speeds;
  double total_elements = 0.0;
  for (std::size_t begin = 0; begin < n; begin += batch) {
    const std::size_t end = std::min(n, begin + batch);
    batch_speeds.clear();
    for (std::size_t j = begin; j < end; ++j) batch_speeds.push_back(speeds_mps[order[j]]);
    const std::vector<float> profile_xy =
        n_profiles == 0 ? std::vector<float>{} : profiles_only.materialise_many(batch_speeds);
    // Elements each agent of the batch was searched against: its profiles plus the fixed part.
    const std::size_t per_agent = profile_xy.size() / ((end - begin) * stride) + set.fixed.size();
    total_elements += static_cast<double>(per_agent) * static_cast<double>(end - begin);
    out.max_elements = std::max(out.max_elements, per_agent);
    const auto count = static_cast<std::ptrdiff_t>(end - begin);
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t j = 0; j < count; ++j) {
      const std::size_t i = order[begin + static_cast<std::size_t>(j)];
      const auto query = trajectories.trajectory(i);
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_k = 0;
      search_nearest(query, profile_xy.data() + static_cast<std::size_t>(j) * n_profiles * stride, n_profiles, 0,
                     metric, best, best_k);
      search_nearest(query, set.fixed.data(), set.fixed.size(), n_profiles, metric, best, best_k);
      out.nearest.distance_m[i] = best;
      out.nearest.element[i] = best_k;
    }
    progress.update(static_cast<std::uint64_t>(end));
  }
  out.mean_elements = n == 0 ? 0.0 : total_elements / static_cast<double>(n);
  out.covered = coverage_at(out.nearest, epsilons_m);
  out.distance = summarise_distances(out.nearest.distance_m);
  out.seconds = detail::seconds_since(start);
  return out;
}

std::vector<CurvePoint> fixed_cover_curve(const TrajectorySet& candidates,
                                          const std::vector<double>& epsilons_m,
                                          bool show_progress) {
  std::vector<CurvePoint> curve;
  for (double eps : epsilons_m) {
    FixedCoverOptions options;
    options.epsilon_m = eps;
    options.show_progress = show_progress;
    const FixedCoverResult result = greedy_cover(candidates, options);
    curve.push_back({eps, result.chosen.size(), result.seconds});
  }
  return curve;
}

}  // namespace covernet::trajset
