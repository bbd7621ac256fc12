#pragma once
// Planar positions and poses in metres and radians, in doubles: geometry accumulates.

#include <cmath>

namespace covernet::geometry {

struct Vec2 {
  double x = 0.0;  // m
  double y = 0.0;  // m

  friend Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
  friend Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
  friend Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
  friend bool operator==(Vec2 a, Vec2 b) = default;
  double norm() const { return std::hypot(x, y); }
};

// A position and a heading in some frame. yaw_rad is measured counter-clockwise from
// that frame's +x axis (the nuScenes global convention: yaw 0 faces east).
struct Pose2 {
  Vec2 position;
  double yaw_rad = 0.0;
};

// Wraps an angle to [-pi, pi).
double wrap_angle(double angle_rad);

}  // namespace covernet::geometry
