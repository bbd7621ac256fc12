#pragma once
// Lane centerlines of the map expansion: arcline_path_3 records (three pieces, each a
// left arc, a right arc or a straight, of one radius) and their discretization, with
// the same formulas as the devkit (nuscenes/map_expansion/arcline_path_utils.py:
// discretize, pose_at_length, discretize_lane), so points and headings agree to rounding.
// Poses are global (x, y in m; yaw in rad, counter-clockwise from east).

#include <array>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::data::nuscenes {

struct ArclinePath {
  geometry::Pose2 start_pose, end_pose;
  std::string shape;                          // three of L, R, S, e.g. "LSR"
  double radius_m = 0.0;
  std::array<double, 3> segment_length_m{};   // length of each of the three pieces
  double length_m() const { return segment_length_m[0] + segment_length_m[1] + segment_length_m[2]; }
};

// The devkit's compute_segment_sign: +1 left, -1 right, 0 straight, per piece.
std::array<int, 3> arcline_segment_signs(const std::string& shape);

// The pose `length_m` along the path (clamped to its length), as pose_at_length.
geometry::Pose2 arcline_pose_at_length(const ArclinePath& path, double length_m);

// The devkit's discretize: n = int(max(ceil(L / resolution) + 1.5, 2)) poses evenly
// spaced from the start to the end of the path, both included.
std::vector<geometry::Pose2> discretize_arcline(const ArclinePath& path, double resolution_m);

// The devkit's discretize_lane: the concatenated discretizations of a lane's paths
// (a pose where two paths meet appears twice, as in the devkit).
std::vector<geometry::Pose2> discretize_lane(const std::vector<ArclinePath>& lane,
                                             double resolution_m);

// The devkit's principal_value: an angle in [-pi, pi).
double principal_value(double angle_rad);

}  // namespace covernet::data::nuscenes
