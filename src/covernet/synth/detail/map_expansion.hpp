#pragma once
// A RoadMap as a nuScenes map expansion file (schema v1.3, as read by the devkit's
// NuScenesMap at d9de17a): node/line/polygon primitives, the semantic layers, the
// arcline paths of every lane and lane connector, and their connectivity.

#include <cstdint>
#include <nlohmann/json.hpp>

#include "covernet/synth/road_map.hpp"

namespace covernet::synth {

// Tokens are make_token(token_seed, "map:<layer>", index): the same map and seed give the
// same file byte for byte. Road lanes and bends go to `lane`, intersection connectors to
// `lane_connector`; `arcline_path_3` and `connectivity` are keyed by both.
nlohmann::ordered_json map_expansion_json(const RoadMap& map, std::uint64_t token_seed);

// The token of lane `index` (RoadMap::lanes order) in that file.
std::string lane_token(std::uint64_t token_seed, std::size_t index);

}  // namespace covernet::synth
