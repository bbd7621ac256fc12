#pragma once
// Test support: the devkit helper's inputs for the 43 scene-0103 tokens
// (../shared/data/reference/helper_scene-0103.json) as data::AgentSample values, so that
// the baselines and metrics can be checked against the devkit before the data layer
// exists. null (the devkit's NaN) becomes an empty optional.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/core/error.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/geometry/quaternion.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/test_paths.hpp"

namespace covernet::testing {

inline std::vector<geometry::Vec2> helper_points(const nlohmann::ordered_json& j) {
  std::vector<geometry::Vec2> out;
  for (const auto& p : j) out.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
  return out;
}

inline std::optional<double> helper_optional(const nlohmann::ordered_json& j) {
  if (j.is_null()) return std::nullopt;
  return j.get<double>();
}

// In the file's order of tokens.
inline std::vector<data::AgentSample> read_helper_reference(const std::filesystem::path& path) {
  const auto root = nlohmann::ordered_json::parse(io::read_file(path));
  std::vector<data::AgentSample> out;
  for (const auto& [token, r] : root.items()) {
    data::AgentSample s;
    s.instance_token = r.at("instance").get<std::string>();
    s.sample_token = r.at("sample").get<std::string>();
    if (s.token() != token) throw InputError(located(path.string(), "record " + token + " names another token"));
    s.category = r.at("category").get<std::string>();
    s.map_name = r.at("map").get<std::string>();
    for (int i = 0; i < 3; ++i) s.translation[i] = r.at("translation").at(i).get<double>();
    const auto& q = r.at("rotation");
    s.rotation = geometry::Quaternion::from_wxyz(
        {q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(), q.at(3).get<double>()});
    s.yaw_rad = geometry::quaternion_yaw(s.rotation);
    s.past_agent = helper_points(r.at("past_2s_agent"));
    s.past_global = helper_points(r.at("past_2s_global"));
    s.future_agent = helper_points(r.at("future_6s_agent"));
    s.future_global = helper_points(r.at("future_6s_global"));
    s.speed_mps = helper_optional(r.at("velocity"));
    s.acceleration_mps2 = helper_optional(r.at("acceleration"));
    s.heading_change_rate_radps = helper_optional(r.at("heading_change_rate"));
    out.push_back(std::move(s));
  }
  return out;
}

inline std::filesystem::path helper_reference_path() {
  return shared_data() / "reference" / "helper_scene-0103.json";
}

}  // namespace covernet::testing
