#pragma once
// The grid of control profiles a dynamic set is pruned from (paper §3.3): constant
// lateral and longitudinal accelerations over the horizon, or — with more than one
// segment end — piecewise-constant ones over a non-uniform horizon, every combination of
// grid values per segment (the count grows as (lateral x longitudinal)^segments: keep
// the grids coarse then).

#include <cstddef>
#include <string>
#include <vector>

#include "covernet/trajset/bicycle_model.hpp"

namespace covernet::trajset {

// Values min, min + step, ..., up to max (inclusive within step/1000), m/s^2.
struct GridAxis {
  double min = 0.0;
  double max = 0.0;
  double step = 1.0;  // > 0
  std::vector<double> values() const;
  std::string validate(const std::string& name) const;
};

struct ControlGridOptions {
  // Lateral acceleration, left positive: |a_lat| up to 4 m/s^2 covers urban driving.
  GridAxis lateral_accel_mps2{-4.0, 4.0, 0.25};
  // Longitudinal acceleration: hard braking to moderate acceleration.
  GridAxis longitudinal_accel_mps2{-4.0, 3.0, 0.25};
  // Segment ends in s, strictly increasing, the last >= the horizon; {6.0}: constant
  // profiles over nuScenes' 6 s. Empty is invalid.
  std::vector<double> segment_ends_s{6.0};

  std::string validate() const;
  std::size_t profile_count() const;
};

// The profiles in a fixed order: segment 0's values vary slowest; within a segment,
// lateral slowest, longitudinal fastest. Throws InputError when invalid.
std::vector<ControlProfile> make_control_profiles(const ControlGridOptions& grid);

// Parses "lat=MIN:MAX:STEP,lon=MIN:MAX:STEP" (either part may be left out) onto `grid`.
// Returns an empty string on success, else what is wrong with `text`.
std::string parse_control_grid(const std::string& text, ControlGridOptions& grid);

}  // namespace covernet::trajset
