#include "covernet/geometry/frames.hpp"

#include <cmath>
#include <numbers>

namespace covernet::geometry {

namespace {
// The devkit's angle_of_rotation: pi/2 + sign(-yaw) * |yaw|, i.e. pi/2 - yaw.
double angle_of_rotation(double yaw_rad) {
  const double sign = yaw_rad > 0 ? 1.0 : (yaw_rad < 0 ? -1.0 : 0.0);
  return std::numbers::pi / 2 + (-sign) * std::abs(yaw_rad);
}
}  // namespace

AgentFrame::AgentFrame(Vec2 translation, double yaw_rad)
    : translation_(translation),
      yaw_rad_(yaw_rad),
      cos_(std::cos(angle_of_rotation(yaw_rad))),
      sin_(std::sin(angle_of_rotation(yaw_rad))) {}

AgentFrame::AgentFrame(Vec2 translation, const Quaternion& rotation)
    : AgentFrame(translation, quaternion_yaw(rotation)) {}

Vec2 AgentFrame::to_local(Vec2 global) const {
  const Vec2 d = global - translation_;
  return {cos_ * d.x - sin_ * d.y, sin_ * d.x + cos_ * d.y};
}

Vec2 AgentFrame::to_global(Vec2 local) const {
  // Rotation by -angle: [[cos, sin], [-sin, cos]].
  return Vec2{cos_ * local.x + sin_ * local.y, -sin_ * local.x + cos_ * local.y} + translation_;
}

double AgentFrame::yaw_to_local(double global_yaw_rad) const {
  return wrap_angle(global_yaw_rad + angle_of_rotation(yaw_rad_));
}

std::vector<Vec2> AgentFrame::to_local(std::span<const Vec2> global) const {
  std::vector<Vec2> out;
  out.reserve(global.size());
  for (Vec2 p : global) out.push_back(to_local(p));
  return out;
}

std::vector<Vec2> AgentFrame::to_global(std::span<const Vec2> local) const {
  std::vector<Vec2> out;
  out.reserve(local.size());
  for (Vec2 p : local) out.push_back(to_global(p));
  return out;
}

}  // namespace covernet::geometry
