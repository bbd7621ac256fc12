#include "covernet/predict/physics.hpp"

#include <cmath>
#include <sstream>

#include "covernet/core/error.hpp"

namespace covernet::predict {

namespace {

double or_zero(const std::optional<double>& q) {
  // The devkit replaces NaN by 0 (np.isnan); an absent value is the devkit's NaN.
  return (q && !std::isnan(*q)) ? *q : 0.0;
}

// numpy.arange(dt, seconds + dt, dt) as numpy computes it: length
// ceil((stop - start) / step), values start + i * (second - first).
std::vector<double> future_times(const PhysicsOptions& o) {
  const double dt = 1.0 / o.frequency_hz;
  const double stop = o.seconds_ahead + dt;
  const auto n = static_cast<std::size_t>(std::ceil((stop - dt) / dt));
  const double delta = (dt + dt) - dt;
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = dt + static_cast<double>(i) * delta;
  return t;
}

Prediction single_mode(const data::AgentSample& s, Trajectory path) {
  Prediction p;
  p.instance_token = s.instance_token;
  p.sample_token = s.sample_token;
  p.modes.push_back(std::move(path));
  p.probabilities.push_back(1.0);
  return p;
}

}  // namespace

std::string PhysicsOptions::validate() const {
  if (!(frequency_hz > 0)) return "frequency_hz = " + std::to_string(frequency_hz) + ": must be positive";
  if (!(seconds_ahead > 0.0) || !std::isfinite(seconds_ahead) || std::fmod(seconds_ahead, 0.5) != 0.0) {
    std::ostringstream os;
    os << "seconds_ahead = " << seconds_ahead << ": must be a positive multiple of 0.5 s (as the devkit's baselines require)";
    return os.str();
  }
  return "";
}

namespace {

void check(const PhysicsOptions& o) {
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError("PhysicsOptions." + problem);
}

}  // namespace

std::size_t PhysicsOptions::timesteps() const { return future_times(*this).size(); }

Kinematics kinematics_from_sample(const data::AgentSample& s) {
  Kinematics k;
  k.x_m = s.translation[0];
  k.y_m = s.translation[1];
  k.yaw_rad = s.yaw_rad;
  k.speed_mps = or_zero(s.speed_mps);
  k.acceleration_mps2 = or_zero(s.acceleration_mps2);
  k.yaw_rate_radps = or_zero(s.heading_change_rate_radps);
  const double hx = std::cos(k.yaw_rad), hy = std::sin(k.yaw_rad);
  k.vx_mps = k.speed_mps * hx;
  k.vy_mps = k.speed_mps * hy;
  k.ax_mps2 = k.acceleration_mps2 * hx;
  k.ay_mps2 = k.acceleration_mps2 * hy;
  return k;
}

Trajectory constant_velocity_heading(const Kinematics& k, const PhysicsOptions& o) {
  check(o);
  Trajectory out;
  for (double t : future_times(o)) out.push_back({k.x_m + t * k.vx_mps, k.y_m + t * k.vy_mps});
  return out;
}

Trajectory constant_acceleration_heading(const Kinematics& k, const PhysicsOptions& o) {
  check(o);
  Trajectory out;
  for (double t : future_times(o)) {
    const double half_t2 = 0.5 * t * t;
    out.push_back({k.x_m + t * k.vx_mps + half_t2 * k.ax_mps2, k.y_m + t * k.vy_mps + half_t2 * k.ay_mps2});
  }
  return out;
}

Trajectory constant_speed_yaw_rate(const Kinematics& k, const PhysicsOptions& o) {
  check(o);
  const double dt = 1.0 / o.frequency_hz;
  const double distance_step = dt * k.speed_mps, yaw_step = dt * k.yaw_rate_radps;
  double x = k.x_m, y = k.y_m, yaw = k.yaw_rad;
  Trajectory out;
  for (std::size_t i = 0, n = o.timesteps(); i < n; ++i) {
    // Moves along the current heading, then turns: the devkit's order.
    x += distance_step * std::cos(yaw);
    y += distance_step * std::sin(yaw);
    out.push_back({x, y});
    yaw += yaw_step;
  }
  return out;
}

Trajectory constant_magnitude_acceleration_yaw_rate(const Kinematics& k, const PhysicsOptions& o) {
  check(o);
  const double dt = 1.0 / o.frequency_hz;
  const double speed_step = dt * k.acceleration_mps2, yaw_step = dt * k.yaw_rate_radps;
  double x = k.x_m, y = k.y_m, yaw = k.yaw_rad, speed = k.speed_mps;
  Trajectory out;
  for (std::size_t i = 0, n = o.timesteps(); i < n; ++i) {
    const double distance_step = dt * speed;
    x += distance_step * std::cos(yaw);
    y += distance_step * std::sin(yaw);
    out.push_back({x, y});
    speed += speed_step;
    yaw += yaw_step;
  }
  return out;
}

ConstantVelocityHeading::ConstantVelocityHeading(PhysicsOptions options) : options_(options) {
  check(options_);
}

Prediction ConstantVelocityHeading::predict(const data::AgentSample& sample) const {
  return single_mode(sample, constant_velocity_heading(kinematics_from_sample(sample), options_));
}

PhysicsOracle::PhysicsOracle(PhysicsOptions options) : options_(options) { check(options_); }

Prediction PhysicsOracle::predict(const data::AgentSample& sample) const {
  const std::size_t n = options_.timesteps();
  if (sample.future_global.size() < n) {
    throw InputError(located("physics_oracle", "agent sample " + sample.token() + " has " +
                                                   std::to_string(sample.future_global.size()) +
                                                   " future points, the oracle needs " +
                                                   std::to_string(n) + " (ground truth over " +
                                                   std::to_string(options_.seconds_ahead) + " s)"));
  }
  const Kinematics k = kinematics_from_sample(sample);
  // The devkit's order; sorted() is stable, so the first wins a tie.
  Trajectory paths[] = {constant_acceleration_heading(k, options_),
                        constant_magnitude_acceleration_yaw_rate(k, options_),
                        constant_speed_yaw_rate(k, options_), constant_velocity_heading(k, options_)};
  std::size_t best = 0;
  double best_norm = 0.0;
  for (std::size_t m = 0; m < std::size(paths); ++m) {
    // np.linalg.norm(path - gt, ord="fro") = sqrt of the summed squares, row-major.
    double sq = 0.0;
    for (std::size_t t = 0; t < n; ++t) {
      const double dx = paths[m][t].x - sample.future_global[t].x;
      const double dy = paths[m][t].y - sample.future_global[t].y;
      sq += dx * dx;
      sq += dy * dy;
    }
    const double norm = std::sqrt(sq);
    if (m == 0 || norm < best_norm) {
      best = m;
      best_norm = norm;
    }
  }
  return single_mode(sample, std::move(paths[best]));
}

std::vector<std::string> physics_predictor_names() {
  return {"constant_velocity_heading", "physics_oracle"};
}

std::unique_ptr<Predictor> make_physics_predictor(std::string_view name, const PhysicsOptions& options) {
  if (name == "constant_velocity_heading") return std::make_unique<ConstantVelocityHeading>(options);
  if (name == "physics_oracle") return std::make_unique<PhysicsOracle>(options);
  std::string known;
  for (const auto& n : physics_predictor_names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown model '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace covernet::predict
