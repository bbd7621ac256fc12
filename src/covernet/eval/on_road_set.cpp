#include "covernet/eval/on_road_set.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::eval {

bool stays_on_road(std::span<const float> trajectory, const geometry::AgentFrame& frame, const DrivableArea& area) {
  for (std::size_t p = 0; p + 1 < trajectory.size(); p += 2) {
    const geometry::Vec2 g = frame.to_global({trajectory[p], trajectory[p + 1]});
    if (!area.contains(g.x, g.y)) return false;
  }
  return true;
}

OnRoadSetCoverage on_road_set_coverage(const trajset::SpeedConditionedSet& set,
                                       const trajset::TrajectorySet& trajectories,
                                       std::span<const float> speeds_mps,
                                       std::span<const geometry::AgentFrame> frames,
                                       std::span<const DrivableArea* const> areas,
                                       const std::vector<double>& epsilons_m, bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = trajectories.size();
  if (speeds_mps.size() != n || frames.size() != n || areas.size() != n) {
    throw InputError("on_road_set_coverage: " + std::to_string(n) + " trajectories but " +
                     std::to_string(speeds_mps.size()) + " speeds, " + std::to_string(frames.size()) + " frames and " +
                     std::to_string(areas.size()) + " drivable areas");
  }
  if (n > 0 && trajectories.horizon() != set.horizon()) {
    throw InputError("on_road_set_coverage: the trajectories have " + std::to_string(trajectories.horizon()) +
                     " points, the set's elements " + std::to_string(set.horizon()));
  }
  OnRoadSetCoverage out;
  out.kept.assign(n, 0);
  out.nearest_m.assign(n, std::numeric_limits<double>::infinity());
  out.min_kept = n == 0 ? 0 : std::numeric_limits<std::size_t>::max();
  double elements = 0.0, kept = 0.0;
  Progress progress("on-road coverage", n, show_progress);
  for (std::size_t i = 0; i < n; ++i) {
    if (areas[i] == nullptr) throw InputError("on_road_set_coverage: trajectory " + std::to_string(i) + " has no drivable area");
    const trajset::TrajectorySet mine = set.materialise(speeds_mps[i]);
    const auto future = trajectories.trajectory(i);
    out.off_road += stays_on_road(future, frames[i], *areas[i]) ? 0 : 1;
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const auto element = mine.trajectory(k);
      if (!stays_on_road(element, frames[i], *areas[i])) continue;
      ++out.kept[i];
      out.nearest_m[i] = std::min(out.nearest_m[i], trajset::trajectory_distance(element, future, trajset::Metric::kMax));
    }
    elements += static_cast<double>(mine.size());
    kept += static_cast<double>(out.kept[i]);
    out.min_kept = std::min(out.min_kept, out.kept[i]);
    out.max_kept = std::max(out.max_kept, out.kept[i]);
    out.without_elements += out.kept[i] == 0 ? 1 : 0;
    progress.update(i + 1);
  }
  if (n > 0) {
    out.mean_elements = elements / static_cast<double>(n);
    out.mean_kept = kept / static_cast<double>(n);
  }
  out.covered = trajset::coverage_at(out.nearest_m, epsilons_m);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace covernet::eval
