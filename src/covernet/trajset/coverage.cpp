#include "covernet/trajset/coverage.hpp"

#include <algorithm>
#include <limits>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/trajset/fixed_cover.hpp"

namespace covernet::trajset {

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
      for (std::size_t k = 0; k < set.size(); ++k) {
        const double d = trajectory_distance_bounded(query, set.trajectory(k), metric, best);
        if (d < best) {
          best = d;
          best_k = k;
        }
      }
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
