#include "covernet/model/physics_element.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "covernet/predict/physics.hpp"

namespace covernet::model {

torch::Tensor constant_velocity_times(std::int64_t horizon) {
  if (horizon < 1) throw std::invalid_argument("constant_velocity_times: horizon must be >= 1");
  predict::PhysicsOptions options;
  options.frequency_hz = kModelFrequencyHz;
  options.seconds_ahead = static_cast<double>(horizon) / kModelFrequencyHz;  // a multiple of 0.5 s
  // The baseline at 1 m/s straight along +y from the origin: its y values are its times.
  predict::Kinematics unit;
  unit.vy_mps = 1.0;
  const predict::Trajectory path = predict::constant_velocity_heading(unit, options);
  if (static_cast<std::int64_t>(path.size()) != horizon) {
    throw std::logic_error("constant_velocity_times: the baseline gives " + std::to_string(path.size()) +
                           " points for a horizon of " + std::to_string(horizon));
  }
  std::vector<float> t;
  t.reserve(path.size());
  for (const auto& p : path) t.push_back(static_cast<float>(p.y));
  return torch::tensor(t, torch::kFloat32);
}

torch::Tensor constant_velocity_element(const torch::Tensor& state, const torch::Tensor& times,
                                        const torch::Device& device) {
  const torch::Tensor speed = state.detach().to(device, torch::kFloat32).select(1, 0).unsqueeze(1);  // [B, 1]
  const torch::Tensor ahead = speed * times.to(device).unsqueeze(0);                                   // [B, T]
  return torch::stack({torch::zeros_like(ahead), ahead}, 2);
}

}  // namespace covernet::model
