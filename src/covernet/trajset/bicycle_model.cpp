#include "covernet/trajset/bicycle_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

int BicycleModelOptions::steps_per_output() const {
  return std::max(1, static_cast<int>(std::lround(dt_s / step_s)));
}

std::string BicycleModelOptions::validate() const {
  using detail::invalid_field;
  if (!(wheelbase_m > 0.0) || !std::isfinite(wheelbase_m)) {
    return invalid_field("wheelbase_m", wheelbase_m, "must be > 0 and finite");
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return invalid_field("dt_s", dt_s, "must be > 0 and finite");
  if (horizon == 0) return invalid_field("horizon", horizon, "must be >= 1");
  if (!(step_s > 0.0) || !(step_s <= dt_s)) return invalid_field("step_s", step_s, "must be in (0, dt_s]");
  if (!(max_steer_rad >= 0.0) || !(max_steer_rad < 1.5707963267948966)) {
    return invalid_field("max_steer_rad", max_steer_rad, "must be in [0, pi/2) (0: unlimited)");
  }
  if (!(lateral_speed_floor_mps > 0.0) || !std::isfinite(lateral_speed_floor_mps)) {
    return invalid_field("lateral_speed_floor_mps", lateral_speed_floor_mps, "must be > 0 and finite");
  }
  return {};
}

ControlProfile ControlProfile::constant(double lateral_accel_mps2, double accel_mps2,
                                        double horizon_s) {
  ControlProfile p;
  p.input = SteeringInput::kLateralAccel;
  p.segments.push_back({horizon_s, lateral_accel_mps2, accel_mps2});
  return p;
}

std::string ControlProfile::validate() const {
  if (segments.empty()) return "segments = []: a control profile needs at least one segment";
  double previous = 0.0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const ControlSegment& g = segments[s];
    const std::string field = "segments[" + std::to_string(s) + "].";
    if (!std::isfinite(g.steer)) return detail::invalid_field(field + "steer", g.steer, "must be finite");
    if (!std::isfinite(g.accel_mps2)) {
      return detail::invalid_field(field + "accel_mps2", g.accel_mps2, "must be finite");
    }
    if (!(g.until_s > previous)) {
      std::ostringstream rule;
      rule << "must exceed the previous segment's end " << previous;
      return detail::invalid_field(field + "until_s", g.until_s, rule.str());
    }
    previous = g.until_s;
  }
  return {};
}

namespace {

// The controls of one sub-step, with the steering reduced to what the yaw rate needs.
struct StepControls {
  SteeringInput input;
  double steer;
  double accel;
  double tan_limit;  // |tan(u_steer)| limit; infinity when unlimited
  double wheelbase;
  double speed_floor;
};

// theta' = v tan(u_steer) / b, with tan(u_steer) = a_lat b / max(v, floor)^2 for
// lateral-acceleration input.
inline double yaw_rate(const StepControls& c, double v) {
  double tan_steer;
  if (c.input == SteeringInput::kSteerAngle) {
    tan_steer = std::tan(c.steer);
  } else {
    const double vf = std::max(v, c.speed_floor);
    tan_steer = c.steer * c.wheelbase / (vf * vf);
  }
  tan_steer = std::clamp(tan_steer, -c.tan_limit, c.tan_limit);
  return v * tan_steer / c.wheelbase;
}

// sin and cos of a small angle d by Taylor series (error < 1e-19 for |d| <= 0.25): the
// RK4 stages differ from the step's start by small turns, and rotating the start's
// (sin, cos) by them costs a fraction of four library calls — integration is the hot
// part of building a profile table. Larger turns use the library.
struct SinCos {
  double s, c;
};
inline SinCos small_turn(double d) {
  if (!(std::abs(d) <= 0.25)) return {std::sin(d), std::cos(d)};
  const double d2 = d * d;
  const double s = d * (1 - d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42 * (1 - d2 / 72 * (1 - d2 / 110 * (1 - d2 / 156))))));
  const double c = 1 - d2 / 2 * (1 - d2 / 12 * (1 - d2 / 30 * (1 - d2 / 56 * (1 - d2 / 90 * (1 - d2 / 132)))));
  return {s, c};
}

// The state as integrated: heading as phi = theta - pi/2, the turn away from +y (left
// positive), so that x' = -v sin(phi), y' = v cos(phi) and going straight is phi = 0
// exactly.
struct Internal {
  double x, y, phi, v;
};

// One RK4 step of length h with constant controls, v linear over it (v >= 0 throughout:
// the caller splits steps where v reaches 0). The yaw rate depends on v only and v is
// linear, so stage 1 and 4 use v at the ends and stages 2 and 3 v at the middle.
void rk4(const StepControls& c, Internal& s, double h) {
  if (s.v <= 0.0 && c.accel <= 0.0) {  // at rest with no push forward: nothing moves (v = 0 rule)
    s.v = 0.0;
    return;
  }
  const double v1 = s.v, v2 = std::max(0.0, s.v + 0.5 * h * c.accel), v4 = std::max(0.0, s.v + h * c.accel);
  const double w1 = yaw_rate(c, v1), w2 = yaw_rate(c, v2), w4 = yaw_rate(c, v4);
  // Stage headings phi + d_i: d2 = h/2 w1, d3 = h/2 w2, d4 = h w2 (k3's yaw rate = w2).
  const double s0 = std::sin(s.phi), c0 = std::cos(s.phi);
  const SinCos t2 = small_turn(0.5 * h * w1), t3 = small_turn(0.5 * h * w2), t4 = small_turn(h * w2);
  const double sin2 = s0 * t2.c + c0 * t2.s, cos2 = c0 * t2.c - s0 * t2.s;
  const double sin3 = s0 * t3.c + c0 * t3.s, cos3 = c0 * t3.c - s0 * t3.s;
  const double sin4 = s0 * t4.c + c0 * t4.s, cos4 = c0 * t4.c - s0 * t4.s;
  s.x += h / 6.0 * -(v1 * s0 + 2.0 * v2 * sin2 + 2.0 * v2 * sin3 + v4 * sin4);
  s.y += h / 6.0 * (v1 * c0 + 2.0 * v2 * cos2 + 2.0 * v2 * cos3 + v4 * cos4);
  s.phi += h / 6.0 * (w1 + 4.0 * w2 + w4);
  s.v = v4;
}

// Advances `s` over [t0, t0 + h] with the controls of `segment`, splitting where the
// speed reaches 0.
void advance(const StepControls& c, Internal& s, double h) {
  if (c.accel < 0.0 && s.v > 0.0 && s.v + c.accel * h < 0.0) {
    const double to_stop = -s.v / c.accel;
    rk4(c, s, to_stop);
    s.v = 0.0;  // exactly: the stop is at the end of this sub-step
    return;     // the rest of the step is spent at rest
  }
  rk4(c, s, h);
}

void check(const BicycleModelOptions& options, const ControlProfile& profile) {
  detail::throw_if_invalid("BicycleModelOptions", options.validate());
  detail::throw_if_invalid("ControlProfile", profile.validate());
}

template <typename Sample>
void integrate(const BicycleModelOptions& options, const ControlProfile& profile,
               const BicycleState& start, Sample&& sample) {
  const int per_output = options.steps_per_output();
  const double h = options.dt_s / per_output;
  StepControls c{profile.input, 0.0, 0.0,
                 options.max_steer_rad > 0.0 ? std::tan(options.max_steer_rad)
                                             : std::numeric_limits<double>::infinity(),
                 options.wheelbase_m, options.lateral_speed_floor_mps};
  constexpr double kHalfPi = 1.5707963267948966;
  Internal s{start.x_m, start.y_m, start.heading_rad - kHalfPi, std::max(0.0, start.speed_mps)};
  std::size_t segment = 0;
  for (std::size_t p = 0; p < options.horizon; ++p) {
    for (int k = 0; k < per_output; ++k) {
      // Step [t0, t1], split at segment ends inside it. Times are computed from
      // integers so that they do not drift.
      double t0 = (static_cast<double>(p) * per_output + k) * h;
      const double t1 = (static_cast<double>(p) * per_output + k + 1) * h;
      while (t0 < t1) {
        while (segment + 1 < profile.segments.size() && profile.segments[segment].until_s <= t0) ++segment;
        const bool last = segment + 1 == profile.segments.size();
        const double end = last ? t1 : std::min(t1, profile.segments[segment].until_s);
        c.steer = profile.segments[segment].steer;
        c.accel = profile.segments[segment].accel_mps2;
        advance(c, s, end - t0);
        t0 = end;
      }
    }
    sample(p, BicycleState{s.x, s.y, s.phi + kHalfPi, s.v});
  }
}

}  // namespace

void integrate_bicycle(const BicycleModelOptions& options, const ControlProfile& profile,
                       const BicycleState& start, float* out) {
  check(options, profile);
  integrate(options, profile, start, [&](std::size_t p, const BicycleState& s) {
    out[2 * p] = static_cast<float>(s.x_m);
    out[2 * p + 1] = static_cast<float>(s.y_m);
  });
}

std::vector<BicycleState> integrate_bicycle_states(const BicycleModelOptions& options,
                                                   const ControlProfile& profile,
                                                   const BicycleState& start) {
  check(options, profile);
  std::vector<BicycleState> states(options.horizon);
  integrate(options, profile, start, [&](std::size_t p, const BicycleState& s) { states[p] = s; });
  return states;
}

TrajectorySet bicycle_trajectory(const BicycleModelOptions& options,
                                 const ControlProfile& profile, double speed_mps) {
  std::vector<float> xy(2 * options.horizon);
  BicycleState start;
  start.speed_mps = speed_mps;
  integrate_bicycle(options, profile, start, xy.data());
  return TrajectorySet(1, options.horizon, std::move(xy));
}

}  // namespace covernet::trajset
