#pragma once
// The drivable-area mask the built-in world's nuScenes map table points at: an 8-bit grey
// PNG, 255 on the drivable area and 0 elsewhere, in the devkit's MapMask convention
// (pixel (row, col) is the point x = (col + 0.5) * res, y = (rows - row - 0.5) * res).
// Drawn by covernet itself, so that the world needs no picture library (cairo is optional:
// COVERNET_WITH_CAIRO) and the mask is the same in every build.

#include <filesystem>

#include "covernet/raster/png.hpp"
#include "covernet/synth/road_map.hpp"

namespace covernet::synth {

// A pixel is 255 exactly when RoadMap::on_drivable holds at its centre: each drivable
// piece is filled row by row with point_in_polygon's crossing rule (even-odd, an edge
// counts for y in [its lower end, its upper end)), so the two never disagree.
// ceil(width_m / res) x ceil(height_m / res) pixels; std::invalid_argument unless res > 0.
raster::GrayImage drivable_mask(const RoadMap& map, double resolution_m_per_px);

void write_drivable_mask_png(const RoadMap& map, const std::filesystem::path& path, double resolution_m_per_px);

}  // namespace covernet::synth
