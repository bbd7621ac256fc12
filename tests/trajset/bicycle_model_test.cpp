// The kinematic bicycle model against closed forms: straight line at constant
// acceleration, circles of radius b / tan(delta) and v^2 / a_lat, the stop at v = 0, the
// max(v, 1) rule and piecewise-constant segments.

#include "covernet/trajset/bicycle_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

constexpr double kPi = std::numbers::pi;

BicycleState at_speed(double v) {
  BicycleState s;
  s.speed_mps = v;
  return s;
}

ControlProfile steering_angle(double steer_rad, double accel) {
  ControlProfile p;
  p.input = SteeringInput::kSteerAngle;
  p.segments.push_back({100.0, steer_rad, accel});
  return p;
}

TEST(BicycleModel, StraightLineAtConstantAcceleration) {
  const BicycleModelOptions options;  // 12 points at 2 Hz, 0.05 s internal step
  const auto states = integrate_bicycle_states(options, ControlProfile::constant(0.0, 1.5), at_speed(4.0));
  ASSERT_EQ(states.size(), 12u);
  for (std::size_t p = 0; p < 12; ++p) {
    const double t = 0.5 * static_cast<double>(p + 1);
    EXPECT_NEAR(states[p].x_m, 0.0, 1e-12) << t;  // heading +y: no sideways motion
    EXPECT_NEAR(states[p].y_m, 4.0 * t + 0.5 * 1.5 * t * t, 1e-9) << t;
    EXPECT_NEAR(states[p].speed_mps, 4.0 + 1.5 * t, 1e-12) << t;
    EXPECT_NEAR(states[p].heading_rad, kPi / 2, 1e-12);
  }
  // The float output is the same trajectory: the present excluded, first point at 0.5 s.
  float xy[24];
  integrate_bicycle(options, ControlProfile::constant(0.0, 1.5), at_speed(4.0), xy);
  EXPECT_FLOAT_EQ(xy[1], static_cast<float>(4.0 * 0.5 + 0.75 * 0.25));
  EXPECT_FLOAT_EQ(xy[23], static_cast<float>(4.0 * 6.0 + 0.75 * 36.0));
}

// Turning left from the origin heading +y: the centre is at (-R, 0) and the agent is at
// (-R + R cos(w t), R sin(w t)) with w = v / R.
void expect_on_circle(const std::vector<BicycleState>& states, double radius, double v, double tol) {
  const double w = v / radius;
  for (std::size_t p = 0; p < states.size(); ++p) {
    const double t = 0.5 * static_cast<double>(p + 1);
    EXPECT_NEAR(states[p].x_m, -radius + radius * std::cos(w * t), tol) << "t = " << t;
    EXPECT_NEAR(states[p].y_m, radius * std::sin(w * t), tol) << "t = " << t;
    EXPECT_NEAR(states[p].heading_rad, kPi / 2 + w * t, tol) << "t = " << t;
  }
}

TEST(BicycleModel, CircleOfRadiusWheelbaseOverTanSteer) {
  BicycleModelOptions options;
  options.wheelbase_m = 2.5;
  const double steer = 0.2;
  const double radius = 2.5 / std::tan(steer);  // 12.33 m
  expect_on_circle(integrate_bicycle_states(options, steering_angle(steer, 0.0), at_speed(6.0)),
                   radius, 6.0, 1e-7);
  // A right turn mirrors it in x.
  const auto right = integrate_bicycle_states(options, steering_angle(-steer, 0.0), at_speed(6.0));
  const auto left = integrate_bicycle_states(options, steering_angle(steer, 0.0), at_speed(6.0));
  EXPECT_NEAR(right[5].x_m, -left[5].x_m, 1e-12);
  EXPECT_NEAR(right[5].y_m, left[5].y_m, 1e-12);
}

TEST(BicycleModel, LateralAccelerationGivesCircleOfRadiusVSquaredOverA) {
  // a_lat = v^2 / R at constant speed; the wheelbase cancels in this form.
  for (double b : {2.0, 3.5}) {
    BicycleModelOptions options;
    options.wheelbase_m = b;
    expect_on_circle(integrate_bicycle_states(options, ControlProfile::constant(2.0, 0.0), at_speed(5.0)),
                     25.0 / 2.0, 5.0, 1e-7);
  }
  // ...unless the steering angle is limited: tan(0.1) * R = b gives R = 27.9 m > 12.5 m.
  BicycleModelOptions limited;
  limited.max_steer_rad = 0.1;
  expect_on_circle(integrate_bicycle_states(limited, ControlProfile::constant(2.0, 0.0), at_speed(5.0)),
                   2.8 / std::tan(0.1), 5.0, 1e-7);
}

TEST(BicycleModel, MaxOfSpeedAndOneRule) {
  // Below 1 m/s the conversion uses 1 m/s: yaw rate = v a_lat / 1, so at v = 0.5 and
  // a_lat = 1 the radius is v / (v a_lat) = 1 m, not v^2 / a_lat = 0.25 m.
  const BicycleModelOptions options;
  expect_on_circle(integrate_bicycle_states(options, ControlProfile::constant(1.0, 0.0), at_speed(0.5)),
                   1.0, 0.5, 1e-7);
  // At 1 m/s both rules agree (R = 1 m); above it the plain rule holds: v = 2, R = 4 m.
  expect_on_circle(integrate_bicycle_states(options, ControlProfile::constant(1.0, 0.0), at_speed(2.0)),
                   4.0, 2.0, 1e-7);
}

TEST(BicycleModel, BrakingStopsAtZeroAndStaysThere) {
  const BicycleModelOptions options;
  // v0 = 1.3 m/s, a = -1: stops at t = 1.3 s (not on a step boundary) after 0.845 m.
  const auto states = integrate_bicycle_states(options, ControlProfile::constant(0.0, -1.0), at_speed(1.3));
  EXPECT_NEAR(states[0].y_m, 1.3 * 0.5 - 0.125, 1e-12);
  EXPECT_NEAR(states[1].y_m, 1.3 - 0.5, 1e-12);
  for (std::size_t p = 2; p < 12; ++p) {
    EXPECT_NEAR(states[p].y_m, 0.5 * 1.3 * 1.3, 1e-12) << p;
    EXPECT_EQ(states[p].speed_mps, 0.0) << p;  // never negative, never reversing
  }
  // Turning while braking: the heading stops changing once the vehicle stops.
  const auto turning = integrate_bicycle_states(options, ControlProfile::constant(3.0, -2.0), at_speed(2.0));
  for (std::size_t p = 2; p < 12; ++p) {
    EXPECT_EQ(turning[p].x_m, turning[1].x_m);
    EXPECT_EQ(turning[p].heading_rad, turning[1].heading_rad);
  }
  // At rest with a negative acceleration: nothing moves.
  const auto rest = integrate_bicycle_states(options, ControlProfile::constant(2.0, -3.0), at_speed(0.0));
  EXPECT_EQ(rest[11].x_m, 0.0);
  EXPECT_EQ(rest[11].y_m, 0.0);
  // A negative initial speed is taken as 0 (speed never negative).
  EXPECT_EQ(integrate_bicycle_states(options, ControlProfile::constant(0.0, 0.0), at_speed(-1.0))[11].y_m, 0.0);
  // Starting from rest: y = a t^2 / 2.
  EXPECT_NEAR(integrate_bicycle_states(options, ControlProfile::constant(0.0, 2.0), at_speed(0.0))[3].y_m,
              0.5 * 2.0 * 4.0, 1e-12);
}

TEST(BicycleModel, PiecewiseConstantSegments) {
  const BicycleModelOptions options;
  ControlProfile p;
  // +1 m/s^2 until 1.23 s (inside an internal step), then -1 m/s^2: from rest,
  // v(1.23) = 1.23, y(1.23) = 0.75645; then it brakes to a stop at 2.46 s, y = 1.5129.
  p.segments = {{1.23, 0.0, 1.0}, {6.0, 0.0, -1.0}};
  const auto s = integrate_bicycle_states(options, p, at_speed(0.0));
  EXPECT_NEAR(s[0].y_m, 0.125, 1e-12);
  const double t = 1.5, tau = t - 1.23;
  EXPECT_NEAR(s[2].y_m, 0.5 * 1.23 * 1.23 + 1.23 * tau - 0.5 * tau * tau, 1e-12);
  EXPECT_NEAR(s[2].speed_mps, 1.23 - tau, 1e-12);
  EXPECT_NEAR(s[11].y_m, 1.23 * 1.23, 1e-12);
}

TEST(BicycleModel, InvalidOptionsAndProfilesAreRefused) {
  BicycleModelOptions options;
  options.wheelbase_m = 0.0;
  EXPECT_NE(options.validate().find("wheelbase_m"), std::string::npos);
  options = {};
  options.step_s = 0.7;
  EXPECT_NE(options.validate().find("step_s"), std::string::npos);
  float xy[24];
  EXPECT_THROW(integrate_bicycle(options, ControlProfile::constant(0, 0), at_speed(1), xy),
               InputError);
  ControlProfile p;
  p.segments = {{2.0, 0.0, 0.0}, {1.0, 0.0, 0.0}};
  EXPECT_NE(p.validate().find("until_s"), std::string::npos);
  EXPECT_NE(ControlProfile{}.validate(), "");
  EXPECT_NE(ControlProfile::constant(NAN, 0.0).validate(), "");
}

}  // namespace
}  // namespace covernet::trajset
