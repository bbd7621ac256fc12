#pragma once
// A PNG overview of a scene of the synthetic world: map layers, lanes, every agent's track
// over the scene and its box at the first sample. Drawn with viz's Canvas, so it needs a
// build with cairo (viz::pictures_available(); InputError saying so otherwise).

#include <filesystem>

#include "covernet/synth/road_map.hpp"
#include "covernet/synth/traffic.hpp"

namespace covernet::synth {

// Overview of a scene; the longer side is `max_side_px` pixels. North up.
void write_overview_png(const RoadMap& map, const SceneTracks& tracks,
                        const std::filesystem::path& path, int max_side_px = 1200);

}  // namespace covernet::synth
