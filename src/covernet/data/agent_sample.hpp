#pragma once
// What every model, baseline and metric consumes about one agent at one sample: the
// nuScenes devkit's PredictHelper quantities for token "<instance>_<sample>".
//
// Conventions (nuscenes/prediction/helper.py):
//  - past_*: annotations strictly before the sample, NEWEST FIRST, up to the seconds
//    asked for; future_*: annotations strictly after it, oldest first.
//  - *_agent: agent frame of this annotation (geometry::AgentFrame: +y ahead, +x right);
//    *_global: nuScenes global frame (x, y), metres.
//  - speed, acceleration, heading_change_rate: the devkit's finite differences; where
//    the devkit gives NaN (no previous annotation, or a gap > 1.5 s) the optional is
//    empty. Model inputs never see NaN: they get 0 plus a validity flag (see
//    model_input_kinematics below).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"
#include "covernet/geometry/quaternion.hpp"

namespace covernet::data {

struct AgentSample {
  std::string instance_token;
  std::string sample_token;
  std::string category;  // e.g. "vehicle.car"
  std::string map_name;  // e.g. "boston-seaport"

  std::array<double, 3> translation{};  // global x, y, z, m
  geometry::Quaternion rotation;        // global, [w, x, y, z]
  double yaw_rad = 0.0;                 // geometry::quaternion_yaw(rotation)

  std::vector<geometry::Vec2> past_agent, past_global;      // newest first
  std::vector<geometry::Vec2> future_agent, future_global;  // oldest first

  std::optional<double> speed_mps;                   // devkit get_velocity_for_agent
  std::optional<double> acceleration_mps2;           // devkit get_acceleration_for_agent
  std::optional<double> heading_change_rate_radps;   // devkit get_heading_change_rate_for_agent

  std::string token() const { return instance_token + "_" + sample_token; }
  geometry::Vec2 position() const { return {translation[0], translation[1]}; }
};

// Kinematics as a model input: NaN-free. A quantity the devkit cannot compute becomes
// 0 with its flag set to 0; a known one keeps its value with flag 1.
struct ModelKinematics {
  float speed_mps = 0.0f, acceleration_mps2 = 0.0f, heading_change_rate_radps = 0.0f;
  float speed_valid = 0.0f, acceleration_valid = 0.0f, heading_change_rate_valid = 0.0f;
};

ModelKinematics model_input_kinematics(const AgentSample& sample);

}  // namespace covernet::data
