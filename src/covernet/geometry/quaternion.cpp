#include "covernet/geometry/quaternion.hpp"

#include <cmath>
#include <stdexcept>

namespace covernet::geometry {

Quaternion Quaternion::from_yaw(double yaw_rad) {
  return {std::cos(yaw_rad / 2), 0.0, 0.0, std::sin(yaw_rad / 2)};
}

double quaternion_yaw(const Quaternion& q) {
  const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  if (!(n > 0.0)) throw std::invalid_argument("quaternion_yaw: zero or NaN quaternion");
  const double w = q.w / n, x = q.x / n, y = q.y / n, z = q.z / n;
  // First column of the rotation matrix: R * [1, 0, 0].
  const double vx = 1.0 - 2.0 * (y * y + z * z);
  const double vy = 2.0 * (x * y + w * z);
  return std::atan2(vy, vx);
}

}  // namespace covernet::geometry
