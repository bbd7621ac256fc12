#pragma once
// Unit quaternions as nuScenes stores rotations: [w, x, y, z].

#include <array>

namespace covernet::geometry {

struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;

  static Quaternion from_wxyz(const std::array<double, 4>& q) { return {q[0], q[1], q[2], q[3]}; }
  // A rotation of yaw_rad about +z.
  static Quaternion from_yaw(double yaw_rad);
};

// Yaw in radians, (-pi, pi], as the nuScenes devkit computes it
// (nuscenes.eval.common.utils.quaternion_yaw): rotate the unit x vector by the
// (normalised) quaternion and take atan2 of its projection onto the xy plane. Works for
// quaternions with pitch and roll too. Throws std::invalid_argument for a zero quaternion.
double quaternion_yaw(const Quaternion& q);

}  // namespace covernet::geometry
