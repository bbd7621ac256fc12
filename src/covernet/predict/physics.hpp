#pragma once
// The physics baselines of the CoverNet paper (§4.2), with the nuScenes devkit's exact
// arithmetic (nuscenes/prediction/models/physics.py at d9de17a), so that our
// predictions equal the devkit's to rounding.
//
// All positions are in the global frame (metres), headings counter-clockwise from east
// (radians); the present is excluded, the first point lies dt = 1 / frequency_hz ahead.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/predict/prediction.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::predict {

struct PhysicsOptions {
  // Horizon; the devkit requires a multiple of 0.5 s.
  double seconds_ahead = 6.0;
  // Points per second; the devkit's models fix 2 Hz (nuScenes keyframes).
  int frequency_hz = 2;

  // Empty when usable, else "<field> = <value>: <rule>".
  std::string validate() const;
  // Points per mode: the length of numpy's arange(dt, seconds + dt, dt).
  std::size_t timesteps() const;
};

// The devkit's KinematicsData (_kinematics_from_tokens). Speed, acceleration and yaw
// rate the devkit cannot compute (NaN: first annotation of a track, or a gap) are 0 —
// the devkit's rule, which makes such an agent stand still or drive straight.
struct Kinematics {
  double x_m = 0, y_m = 0;            // global position
  double vx_mps = 0, vy_mps = 0;      // speed along the heading
  double ax_mps2 = 0, ay_mps2 = 0;    // scalar acceleration along the heading
  double speed_mps = 0;
  double yaw_rate_radps = 0;
  double acceleration_mps2 = 0;
  double yaw_rad = 0;
};

// From the sample's translation, yaw_rad and devkit kinematics; an empty optional or a
// NaN value becomes 0 (an infinite value is kept, as np.isnan keeps it).
Kinematics kinematics_from_sample(const data::AgentSample& sample);

// The four motion models; each returns options.timesteps() global points.
Trajectory constant_velocity_heading(const Kinematics& k, const PhysicsOptions& options = {});
Trajectory constant_acceleration_heading(const Kinematics& k, const PhysicsOptions& options = {});
Trajectory constant_speed_yaw_rate(const Kinematics& k, const PhysicsOptions& options = {});
Trajectory constant_magnitude_acceleration_yaw_rate(const Kinematics& k,
                                                    const PhysicsOptions& options = {});

// One mode, probability 1: constant velocity and heading.
class ConstantVelocityHeading final : public Predictor {
 public:
  explicit ConstantVelocityHeading(PhysicsOptions options = {});
  std::string name() const override { return "constant_velocity_heading"; }
  Prediction predict(const data::AgentSample& sample) const override;

 private:
  PhysicsOptions options_;
};

// One mode, probability 1: of the four models (in the devkit's order: constant
// acceleration and heading, constant acceleration magnitude and yaw rate, constant speed
// and yaw rate, constant velocity and heading), the one with the smallest Frobenius norm
// of (path - ground truth), i.e. the smallest summed squared point-wise error; the
// first in that order on a tie. Needs sample.future_global to hold at least
// options.timesteps() points (the devkit asserts exactly that many; it asks the helper
// for that horizon, we take the first timesteps() points). Throws InputError otherwise.
class PhysicsOracle final : public Predictor {
 public:
  explicit PhysicsOracle(PhysicsOptions options = {});
  std::string name() const override { return "physics_oracle"; }
  Prediction predict(const data::AgentSample& sample) const override;

 private:
  PhysicsOptions options_;
};

// The names make_physics_predictor knows, in CLI order.
std::vector<std::string> physics_predictor_names();

// "constant_velocity_heading" or "physics_oracle"; throws InputError listing the known
// names otherwise.
std::unique_ptr<Predictor> make_physics_predictor(std::string_view name,
                                                  const PhysicsOptions& options = {});

}  // namespace covernet::predict
