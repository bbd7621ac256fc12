#include "covernet/data/nuscenes/arcline.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace covernet::data::nuscenes {

using geometry::Pose2;

namespace {

// A Lie-algebra element (x, y, yaw) per unit length, as the devkit's break points.
struct Twist {
  double x, y, yaw;
};

double python_mod(double a, double b) {
  double m = std::fmod(a, b);
  if (m != 0.0 && ((m < 0.0) != (b < 0.0))) m += b;
  return m;
}

// get_transformation_at_step: the motion of `twist` over `step` metres.
Twist transformation_at_step(const Twist& t, double step) {
  const double theta = t.yaw * step;
  const double c = std::cos(theta), s = std::sin(theta);
  if (std::abs(t.yaw) < 1e-6) return {t.x * step, t.y * step, theta};
  return {(t.y * (c - 1.0) + t.x * s) / t.yaw, (t.x * (1.0 - c) + t.y * s) / t.yaw, theta};
}

// apply_affine_transformation.
Pose2 apply(const Pose2& pose, const Twist& t) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  return {{c * t.x - s * t.y + pose.position.x, s * t.x + c * t.y + pose.position.y},
          principal_value(pose.yaw_rad + t.yaw)};
}

std::array<Twist, 3> lie_algebra(const ArclinePath& path) {
  const std::array<int, 3> sign = arcline_segment_signs(path.shape);
  std::array<Twist, 3> out{};
  for (int i = 0; i < 3; ++i) out[i] = {1.0, 0.0, sign[i] / path.radius_m};
  return out;
}

}  // namespace

double principal_value(double angle_rad) {
  constexpr double kMin = -std::numbers::pi;
  return python_mod(angle_rad - kMin, 2 * std::numbers::pi) + kMin;
}

std::array<int, 3> arcline_segment_signs(const std::string& shape) {
  std::array<int, 3> sign{};
  sign[0] = (shape == "LRL" || shape == "LSL" || shape == "LSR") ? 1 : -1;
  sign[1] = shape == "RLR" ? 1 : (shape == "LRL" ? -1 : 0);
  sign[2] = (shape == "LRL" || shape == "LSL" || shape == "RSL") ? 1 : -1;
  return sign;
}

Pose2 arcline_pose_at_length(const ArclinePath& path, double pos) {
  pos = std::max(0.0, std::min(pos, path.length_m()));
  Pose2 result = path.start_pose;
  const std::array<Twist, 3> breaks = lie_algebra(path);
  for (int i = 0; i < 3; ++i) {
    const double length = path.segment_length_m[i];
    if (pos <= length) {
      return apply(result, transformation_at_step(breaks[i], pos));
    }
    result = apply(result, transformation_at_step(breaks[i], length));
    pos -= length;
  }
  return result;
}

std::vector<Pose2> discretize_arcline(const ArclinePath& path, double resolution_m) {
  if (!(resolution_m > 0.0)) throw std::invalid_argument("discretize_arcline: resolution_m must be > 0");
  const double path_length = path.length_m();
  const auto n_points = static_cast<std::size_t>(
      std::max(std::ceil(path_length / resolution_m) + 1.5, 2.0));  // int(): truncation
  const double step_m = path_length / static_cast<double>(n_points - 1);
  const std::array<double, 3> cumulative = {
      path.segment_length_m[0], path.segment_length_m[0] + path.segment_length_m[1],
      path_length + step_m};
  const std::array<Twist, 3> poses = lie_algebra(path);
  Pose2 temp = path.start_pose;
  std::size_t g_i = 0;
  double g_s = 0.0;
  std::vector<Pose2> out;
  out.reserve(n_points);
  for (std::size_t step = 0; step < n_points; ++step) {
    const double along = static_cast<double>(step) * step_m;
    if (along > cumulative[g_i]) {
      temp = arcline_pose_at_length(path, along);
      g_s = along;
      ++g_i;
    }
    out.push_back(apply(temp, transformation_at_step(poses[g_i], along - g_s)));
  }
  return out;
}

std::vector<Pose2> discretize_lane(const std::vector<ArclinePath>& lane, double resolution_m) {
  std::vector<Pose2> out;
  for (const ArclinePath& path : lane) {
    const std::vector<Pose2> poses = discretize_arcline(path, resolution_m);
    out.insert(out.end(), poses.begin(), poses.end());
  }
  return out;
}

}  // namespace covernet::data::nuscenes
