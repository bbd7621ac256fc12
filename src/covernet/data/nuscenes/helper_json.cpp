#include "covernet/data/nuscenes/helper_json.hpp"

namespace covernet::data::nuscenes {

namespace {
nlohmann::json points(const std::vector<geometry::Vec2>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (const geometry::Vec2& p : v) out.push_back({p.x, p.y});
  return out;
}
nlohmann::json maybe(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
}  // namespace

nlohmann::json helper_record_json(const AgentSample& s) {
  return {{"instance", s.instance_token},
          {"sample", s.sample_token},
          {"map", s.map_name},
          {"translation", s.translation},
          {"rotation", {s.rotation.w, s.rotation.x, s.rotation.y, s.rotation.z}},
          {"category", s.category},
          {"past_2s_agent", points(s.past_agent)},
          {"past_2s_global", points(s.past_global)},
          {"future_6s_agent", points(s.future_agent)},
          {"future_6s_global", points(s.future_global)},
          {"velocity", maybe(s.speed_mps)},
          {"acceleration", maybe(s.acceleration_mps2)},
          {"heading_change_rate", maybe(s.heading_change_rate_radps)}};
}

}  // namespace covernet::data::nuscenes
