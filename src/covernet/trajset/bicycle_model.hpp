#pragma once
// The kinematic bicycle model of the paper's dynamic sets (§3.3, after LaValle):
//   x' = v cos(theta),  y' = v sin(theta),  theta' = v tan(u_steer) / b,  v' = u_accel
// with wheelbase b (m), steering angle u_steer (rad), longitudinal acceleration u_accel
// (m/s^2). Frame: the agent frame (+y forward, +x right); the agent starts at the
// origin heading +y, i.e. theta = pi/2 measured from +x towards +y.
//
// Controls are piecewise constant in time (ControlProfile: segments over a possibly
// non-uniform horizon). A segment's steering is given either as a steering angle or, as
// in the paper, as a lateral acceleration held constant: at every instant the steering
// is the angle whose circular motion has that lateral acceleration,
//   a_lat = max(v, 1)^2 tan(u_steer) / b   =>   theta' = v a_lat / max(v, 1)^2,
// with max(v, 1 m/s) in place of v because the conversion is ill-defined near v = 0.
// (So in lateral-acceleration form the wheelbase cancels unless the steering angle is
// limited by max_steer_rad.)
//
// Integration: classical RK4 on (x, y, theta, v) in doubles at a fine internal step
// (step_s, default 0.05 s), each output interval dt_s split into round(dt_s / step_s)
// equal steps; the output is sampled every dt_s, T points after the present (present
// excluded). Steps are also split where a control segment ends and where the speed
// reaches zero, so that within each sub-step the controls are constant and v is linear
// (RK4 is then exact for v, and exact for x, y on straight lines at constant
// acceleration). The stage headings are the step's heading rotated by small turns,
// evaluated by series to full double precision (cheaper than four sin/cos calls).
// Rule at v = 0: speed never goes negative. A vehicle braking to a stop stops at the
// instant v reaches 0 and stays there while the acceleration is negative (no
// reversing); a positive acceleration starts it again. At v = 0 the yaw rate is 0 (the
// vehicle does not turn on the spot), which the model gives by itself.

#include <cstddef>
#include <string>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct BicycleModelOptions {
  double wheelbase_m = 2.8;  // b, > 0 (a mid-size car)
  double dt_s = 0.5;         // between output points (nuScenes: 2 Hz)
  std::size_t horizon = 12;  // output points after the present (nuScenes: 12, 6 s)
  double step_s = 0.05;      // internal integration step, > 0, <= dt_s
  // |u_steer| limit in rad, applied after the lateral-acceleration conversion; 0 means
  // unlimited (the paper states no limit).
  double max_steer_rad = 0.0;
  // Floor on the speed in the lateral-acceleration conversion (the paper's 1 m/s).
  double lateral_speed_floor_mps = 1.0;

  double horizon_s() const { return dt_s * static_cast<double>(horizon); }
  // round(dt_s / step_s), >= 1: internal steps per output interval.
  int steps_per_output() const;
  // Empty when valid; otherwise names the field, its value and the rule.
  std::string validate() const;
};

// The part of the agent's present state the model starts from (x = y = 0, theta = pi/2
// by the frame). The longitudinal acceleration and yaw rate of STATES.npy are not state
// of this model: the controls replace them over the horizon.
struct BicycleState {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 1.5707963267948966;  // from +x towards +y; pi/2 = +y
  double speed_mps = 0.0;
};

enum class SteeringInput {
  kLateralAccel,  // `steer` is a lateral acceleration in m/s^2 (the paper's profiles)
  kSteerAngle,    // `steer` is a steering angle in rad
};

// Controls held from the previous segment's end (0 for the first) until `until_s`.
struct ControlSegment {
  double until_s = 0.0;
  double steer = 0.0;        // m/s^2 or rad, by SteeringInput; left turn positive
  double accel_mps2 = 0.0;   // longitudinal
};

// Piecewise-constant controls over the horizon; the last segment also covers any time
// after its until_s, so a single segment is the paper's constant profile.
struct ControlProfile {
  SteeringInput input = SteeringInput::kLateralAccel;
  std::vector<ControlSegment> segments;

  // A constant profile: one segment over the whole horizon.
  static ControlProfile constant(double lateral_accel_mps2, double accel_mps2,
                                 double horizon_s = 1e300);
  // Empty when valid (at least one segment, finite values, until_s strictly increasing).
  std::string validate() const;
};

// Integrates `profile` from `start` and writes the T sampled points (x0, y0, x1, y1, ...,
// float32) to `out` (2 * horizon floats). Throws InputError for invalid options or
// profile.
void integrate_bicycle(const BicycleModelOptions& options, const ControlProfile& profile,
                       const BicycleState& start, float* out);

// The same into doubles (for tests against closed forms), with the state at each
// output time.
std::vector<BicycleState> integrate_bicycle_states(const BicycleModelOptions& options,
                                                   const ControlProfile& profile,
                                                   const BicycleState& start);

// The trajectory of `profile` for an agent at the origin of its frame with speed
// `speed_mps`: one [1, T, 2] set.
TrajectorySet bicycle_trajectory(const BicycleModelOptions& options,
                                 const ControlProfile& profile, double speed_mps);

}  // namespace covernet::trajset
