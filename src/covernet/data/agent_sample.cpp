#include "covernet/data/agent_sample.hpp"

#include <cmath>

namespace covernet::data {

namespace {
void fill(const std::optional<double>& q, float& value, float& valid) {
  if (q && std::isfinite(*q)) {
    value = static_cast<float>(*q);
    valid = 1.0f;
  } else {
    value = 0.0f;
    valid = 0.0f;
  }
}
}  // namespace

ModelKinematics model_input_kinematics(const AgentSample& sample) {
  ModelKinematics k;
  fill(sample.speed_mps, k.speed_mps, k.speed_valid);
  fill(sample.acceleration_mps2, k.acceleration_mps2, k.acceleration_valid);
  fill(sample.heading_change_rate_radps, k.heading_change_rate_radps, k.heading_change_rate_valid);
  return k;
}

}  // namespace covernet::data
