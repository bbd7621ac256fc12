#pragma once
// PNG pictures of the synthetic world, drawn with cairo: a scene overview (map layers,
// lanes, every agent's track over the scene and its box at the first sample) and the
// drivable-area mask the nuScenes map table points at.

#include <filesystem>

#include "covernet/synth/road_map.hpp"
#include "covernet/synth/traffic.hpp"

namespace covernet::synth {

// Overview of a scene; the longer side is `max_side_px` pixels. North up.
void write_overview_png(const RoadMap& map, const SceneTracks& tracks,
                        const std::filesystem::path& path, int max_side_px = 1200);

// 8-bit grayscale mask, 255 on the drivable area, 0 elsewhere, as the devkit's MapMask
// reads it: pixel (row, col) covers x = col * res, y = (height_px - row) * res.
void write_drivable_mask_png(const RoadMap& map, const std::filesystem::path& path,
                             double resolution_m_per_px);

}  // namespace covernet::synth
