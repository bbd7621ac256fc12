#pragma once
// A trajectory set narrowed to each agent's place (beyond the paper, issue 17): of the set
// an agent gets (its speed bin's elements at its speed), only the elements that stay on
// the drivable area at the agent's pose. The map is known at prediction time, also in a
// city no set was built from, and an element that leaves the road there is one a model
// need not score: the paper's CoverNet learns to give such elements low probability
// (§2); this removes them before it has to. Coverage is then measured against the
// elements kept, and "elements per agent" counts only those.
//
// An element stays on the road when every one of its T points, taken to the global frame
// by the agent's frame (geometry::AgentFrame, the devkit's convert_local_coords_to_global),
// is drivable (DrivableArea::contains). Its points only, not the devkit's OffRoadRate
// spline (off_road.hpp): a filter on points is cheaper and never drops an element for a
// corner the spline cuts between two drivable points.

#include <cstddef>
#include <span>
#include <vector>

#include "covernet/eval/off_road.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"

namespace covernet::eval {

// Whether every point of `trajectory` (agent frame, x0, y0, x1, y1, ...) is drivable.
bool stays_on_road(std::span<const float> trajectory, const geometry::AgentFrame& frame, const DrivableArea& area);

struct OnRoadSetCoverage {
  std::vector<std::size_t> kept;  // per trajectory: elements of its set that stay on the road
  // Per trajectory: max point-wise distance to its nearest kept element (+inf when none).
  std::vector<double> nearest_m;
  std::vector<double> covered;    // per epsilon: trajectory::coverage_at(nearest_m, epsilons)
  double mean_kept = 0.0;         // elements per agent after the filter
  std::size_t min_kept = 0, max_kept = 0;
  double mean_elements = 0.0;     // elements per agent before it
  std::size_t without_elements = 0;  // trajectories none of whose elements stay on the road
  std::size_t off_road = 0;          // trajectories that leave the drivable area themselves
  double seconds = 0.0;
};

// Each trajectory against the elements of `set` at its own speed that stay on the road
// of `areas[i]` at `frames[i]` (max point-wise L2, as the cover). Serial: a tiled area
// renders its tiles on first use and is not safe to share between threads. Throws
// InputError when the spans' sizes differ from the trajectories', an area is null, the
// horizons differ, or as SpeedConditionedSet::materialise for a speed.
OnRoadSetCoverage on_road_set_coverage(const trajset::SpeedConditionedSet& set,
                                       const trajset::TrajectorySet& trajectories,
                                       std::span<const float> speeds_mps,
                                       std::span<const geometry::AgentFrame> frames,
                                       std::span<const DrivableArea* const> areas,
                                       const std::vector<double>& epsilons_m, bool show_progress = true);

}  // namespace covernet::eval
