#pragma once
// Pictures of trajectory sets in the agent frame (+y forward drawn up, +x right drawn
// right, equal scale, metres on both axes), the agent at the origin as a red marker:
// the appendix's set visualisations, and a base for pictures of predictions.

#include <optional>
#include <string>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::viz {

// One group of trajectories drawn alike; without a colour, each trajectory gets its own
// along the ramp (index / count), which shows a set's spread.
struct TrajectoryGroup {
  const trajset::TrajectorySet* set = nullptr;
  std::string label;             // legend entry (none when empty)
  std::optional<Color> color;
  double line_width_px = 1.2;
  double alpha = 0.7;
  bool end_points = false;       // a dot at each trajectory's last point
};

struct TrajectoryPictureOptions {
  int width_px = 640;
  int height_px = 720;
  std::string title;
  double margin_m = 2.0;  // around the trajectories' extent (the origin always included)

  std::string validate() const;  // empty when valid
};

// Throws std::invalid_argument for invalid options, a null set, or nothing to draw.
Canvas draw_trajectory_sets(const std::vector<TrajectoryGroup>& groups,
                            const TrajectoryPictureOptions& options);

}  // namespace covernet::viz
