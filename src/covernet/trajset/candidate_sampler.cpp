#include "covernet/trajset/candidate_sampler.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "covernet/core/random.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

std::string CandidateSamplerOptions::validate() const {
  if (horizon == 0) return detail::invalid_field("horizon", horizon, "must be >= 1");
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return detail::invalid_field("dt_s", dt_s, "must be > 0 and finite");
  return {};
}

namespace {

enum class Manoeuvre { kKeepLane, kCurve, kTurnLeft, kTurnRight, kLaneChange, kStop, kStart };

Manoeuvre draw_manoeuvre(Random& rng) {
  const double u = rng.uniform();
  if (u < 0.40) return Manoeuvre::kKeepLane;
  if (u < 0.55) return Manoeuvre::kCurve;
  if (u < 0.65) return Manoeuvre::kTurnLeft;
  if (u < 0.75) return Manoeuvre::kTurnRight;
  if (u < 0.83) return Manoeuvre::kLaneChange;
  if (u < 0.92) return Manoeuvre::kStop;
  return Manoeuvre::kStart;
}

constexpr double kMaxAccel = 4.0;    // m/s^2, longitudinal, both signs
constexpr double kMaxLateral = 4.0;  // m/s^2
constexpr double kStep_s = 0.05;     // integration step
constexpr double kMaxSpeed = 20.0;   // m/s

}  // namespace

SampledCandidates sample_candidates(const CandidateSamplerOptions& options) {
  detail::throw_if_invalid("CandidateSamplerOptions", options.validate());
  Random rng(options.seed);
  const std::size_t n = options.count, horizon = options.horizon;
  std::vector<float> xy(n * horizon * 2);
  std::vector<float> states(n * 3);
  const double total_s = static_cast<double>(horizon) * options.dt_s;
  const int steps_per_point = std::max(1, static_cast<int>(std::lround(options.dt_s / kStep_s)));
  const double h = options.dt_s / steps_per_point;

  for (std::size_t i = 0; i < n; ++i) {
    const Manoeuvre m = draw_manoeuvre(rng);
    double v = std::clamp(rng.normal(8.0, 3.5), 0.5, 18.0);  // m/s
    double accel = std::clamp(rng.normal(0.0, 0.6), -2.0, 1.5);
    // Yaw rate as a function of time: a base curvature plus one manoeuvre window.
    double curvature = rng.normal(0.0, 0.002);  // 1/m, road curvature while keeping lane
    double turn_start_s = 0.0, turn_end_s = 0.0, turn_angle = 0.0;
    double lane_offset_m = 0.0;
    switch (m) {
      case Manoeuvre::kKeepLane: break;
      case Manoeuvre::kCurve: curvature = rng.normal(0.0, 0.02); break;
      case Manoeuvre::kTurnLeft:
      case Manoeuvre::kTurnRight: {
        v = std::clamp(rng.normal(6.0, 2.5), 1.0, 12.0);
        accel = std::clamp(rng.normal(-0.3, 0.5), -1.5, 1.0);
        turn_start_s = rng.uniform(0.0, 0.6 * total_s);
        turn_end_s = turn_start_s + rng.uniform(2.0, 4.0);
        turn_angle = (m == Manoeuvre::kTurnLeft ? 1.0 : -1.0) * rng.normal(std::numbers::pi / 2, 0.15);
        break;
      }
      case Manoeuvre::kLaneChange: {
        lane_offset_m = (rng.chance(0.5) ? 1.0 : -1.0) * rng.uniform(2.8, 3.8);
        turn_start_s = rng.uniform(0.0, 0.5 * total_s);
        turn_end_s = turn_start_s + rng.uniform(2.5, 4.5);
        break;
      }
      case Manoeuvre::kStop: accel = -rng.uniform(0.8, 3.5); break;
      case Manoeuvre::kStart: v = rng.chance(0.5) ? 0.0 : rng.uniform(0.0, 1.0);
                              accel = rng.uniform(0.5, 2.5); break;
    }
    states[i * 3 + 0] = static_cast<float>(v);
    states[i * 3 + 1] = static_cast<float>(accel);

    double x = 0.0, y = 0.0, heading = std::numbers::pi / 2;  // agent frame: +y forward
    double t = 0.0;
    for (std::size_t p = 0; p < horizon; ++p) {
      for (int s = 0; s < steps_per_point; ++s) {
        double yaw_rate = curvature * v;
        if (turn_end_s > turn_start_s && t >= turn_start_s && t < turn_end_s) {
          const double window = turn_end_s - turn_start_s;
          if (m == Manoeuvre::kLaneChange) {
            // A yaw rate of A sin(2 pi tau / W) makes a heading bump that returns to
            // zero, shifting the car sideways by v A W^2 / (2 pi) = lane_offset_m.
            const double phase = 2.0 * std::numbers::pi * (t - turn_start_s) / window;
            yaw_rate += lane_offset_m * 2.0 * std::numbers::pi /
                        (window * window * std::max(v, 1.0)) * std::sin(phase);
          } else {
            yaw_rate += turn_angle / window;
          }
        }
        // Bounded lateral acceleration: v * |yaw rate| <= kMaxLateral.
        if (v > 0.1) yaw_rate = std::clamp(yaw_rate, -kMaxLateral / v, kMaxLateral / v);
        if (p == 0 && s == 0) states[i * 3 + 2] = static_cast<float>(yaw_rate);
        const double a = std::clamp(accel, -kMaxAccel, kMaxAccel);
        // Brake to a stop and stay there (never reverse); no faster than kMaxSpeed.
        const double v_next = std::clamp(v + a * h, 0.0, kMaxSpeed);
        const double v_mean = 0.5 * (v + v_next);
        heading += yaw_rate * h;
        x += v_mean * std::cos(heading) * h;
        y += v_mean * std::sin(heading) * h;
        v = v_next;
        t += h;
      }
      xy[(i * horizon + p) * 2 + 0] = static_cast<float>(x);
      xy[(i * horizon + p) * 2 + 1] = static_cast<float>(y);
    }
  }
  return {TrajectorySet(n, horizon, std::move(xy)), std::move(states)};
}

}  // namespace covernet::trajset
