#pragma once
// An AgentSample as one record of `covernet nuscenes helper`'s output, with exactly the
// keys and meaning of the devkit reference (shared/data/reference/helper_scene-0103.json):
//   past_2s_agent, past_2s_global    [[x, y], ...] newest first (m; agent / global frame)
//   future_6s_agent, future_6s_global [[x, y], ...] oldest first
//   velocity, acceleration, heading_change_rate   m/s, m/s^2, rad/s; null where the
//                                                 devkit gives NaN
//   map, translation [x, y, z], rotation [w, x, y, z], category, instance, sample
// The key names say 2 s / 6 s because those are the challenge's settings; other
// lengths keep the names with the history/horizon actually sampled (see docs/data.md).

#include <nlohmann/json.hpp>

#include "covernet/data/agent_sample.hpp"

namespace covernet::data::nuscenes {

nlohmann::json helper_record_json(const AgentSample& sample);

}  // namespace covernet::data::nuscenes
