#pragma once
// Lane centerlines as chains of straight and circular pieces, in the nuScenes global
// frame (metres, yaw counter-clockwise from +x). Each piece is written to the map
// expansion as one arcline_path_3 record, so that the devkit's discretize_lane turns it
// back into exactly this centerline (arcline_path_utils.py at d9de17a).

#include <nlohmann/json.hpp>
#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::synth {

struct PathPiece {
  geometry::Pose2 start;
  double curvature_per_m = 0.0;  // signed: > 0 turns left (counter-clockwise), 0 straight
  double length_m = 0.0;         // > 0
};

// The pose `s_m` metres along a piece (0 <= s_m <= length), exact for arcs.
geometry::Pose2 piece_pose_at(const PathPiece& piece, double s_m);

class Path {
 public:
  Path() = default;
  // Pieces are chained: each starts where the previous one ends (their start poses are
  // recomputed from `start`). Pieces of length <= 1e-9 m are dropped.
  static Path chain(const geometry::Pose2& start,
                    const std::vector<std::pair<double, double>>& curvature_and_length);

  const std::vector<PathPiece>& pieces() const { return pieces_; }
  double length_m() const { return length_m_; }
  geometry::Pose2 start() const { return pieces_.front().start; }
  geometry::Pose2 end() const { return pose_at(length_m_); }
  // Pose and curvature at arc length s_m, clamped to [0, length].
  geometry::Pose2 pose_at(double s_m) const;
  double curvature_at(double s_m) const;
  // Points every `step_m` (and the end), for polygons and drawing.
  std::vector<geometry::Vec2> sample(double step_m) const;

 private:
  std::size_t piece_index(double& s_m) const;  // s_m becomes the offset in that piece
  std::vector<PathPiece> pieces_;
  std::vector<double> piece_start_s_;
  double length_m_ = 0.0;
};

// The arcline_path_3 records of a path: one per piece. Straight pieces are "LSR" with
// radius 999.999 and segment_length [0, L, 0] (as the real maps write them); arcs are
// "LSL" (left) or "RSR" (right) with segment_length [L, 0, 0].
nlohmann::ordered_json arcline_records(const Path& path);

// A strip of half-width `half_width_m` around the path (left side forward, right side
// back): the lane polygon. Counter-clockwise, first point not repeated.
std::vector<geometry::Vec2> buffer_path(const Path& path, double half_width_m, double step_m);

}  // namespace covernet::synth
