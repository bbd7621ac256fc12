#include "covernet/trajset/refine_to_means.hpp"

#include <cmath>
#include <string>
#include <vector>

#include "covernet/core/error.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::trajset {

TrajectorySet refine_to_means(const TrajectorySet& set, const TrajectorySet& candidates, double epsilon_m,
                              std::size_t iterations) {
  if (!std::isfinite(epsilon_m) || epsilon_m <= 0.0) {
    throw InputError("refine_to_means: epsilon_m = " + std::to_string(epsilon_m) + ": must be a finite number > 0");
  }
  if (set.empty()) throw InputError("refine_to_means: the set is empty");
  if (set.horizon() != candidates.horizon()) {
    throw InputError("refine_to_means: the set has " + std::to_string(set.horizon()) + " points per trajectory, " +
                     "the candidates " + std::to_string(candidates.horizon()));
  }
  TrajectorySet current = set;
  const std::size_t stride = set.stride();
  for (std::size_t it = 0; it < iterations && !candidates.empty(); ++it) {
    const Nearest nearest = nearest_elements(current, candidates, Metric::kMax, /*show_progress=*/false);
    std::vector<double> sums(current.size() * stride, 0.0);
    std::vector<std::size_t> counts(current.size(), 0);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (!within(nearest.distance_m[c], epsilon_m)) continue;
      const std::size_t e = nearest.element[c];
      const auto xy = candidates.trajectory(c);
      for (std::size_t k = 0; k < stride; ++k) sums[e * stride + k] += xy[k];
      ++counts[e];
    }
    std::vector<float> next(current.values());
    for (std::size_t e = 0; e < current.size(); ++e) {
      if (counts[e] == 0) continue;
      for (std::size_t k = 0; k < stride; ++k) {
        next[e * stride + k] = static_cast<float>(sums[e * stride + k] / static_cast<double>(counts[e]));
      }
    }
    current = TrajectorySet(current.size(), current.horizon(), std::move(next));
  }
  return current;
}

}  // namespace covernet::trajset
