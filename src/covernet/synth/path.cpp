#include "covernet/synth/path.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace covernet::synth {

using geometry::Pose2;
using geometry::Vec2;

namespace {
constexpr double kStraight = 1e-12;  // 1/m: below this a piece is straight
}

Pose2 piece_pose_at(const PathPiece& piece, double s_m) {
  const double x0 = piece.start.position.x, y0 = piece.start.position.y;
  const double h0 = piece.start.yaw_rad, k = piece.curvature_per_m;
  if (std::abs(k) < kStraight) {
    return {{x0 + s_m * std::cos(h0), y0 + s_m * std::sin(h0)}, h0};
  }
  const double h = h0 + k * s_m;
  return {{x0 + (std::sin(h) - std::sin(h0)) / k, y0 - (std::cos(h) - std::cos(h0)) / k},
          geometry::wrap_angle(h)};
}

Path Path::chain(const Pose2& start, const std::vector<std::pair<double, double>>& curvature_and_length) {
  Path path;
  Pose2 pose = start;
  pose.yaw_rad = geometry::wrap_angle(pose.yaw_rad);
  for (const auto& [k, length] : curvature_and_length) {
    if (!(length > 1e-9)) continue;
    const PathPiece piece{pose, k, length};
    path.pieces_.push_back(piece);
    path.piece_start_s_.push_back(path.length_m_);
    path.length_m_ += length;
    pose = piece_pose_at(piece, length);
  }
  if (path.pieces_.empty()) throw std::invalid_argument("Path::chain: no piece of positive length");
  return path;
}

std::size_t Path::piece_index(double& s_m) const {
  s_m = std::clamp(s_m, 0.0, length_m_);
  const auto it = std::upper_bound(piece_start_s_.begin(), piece_start_s_.end(), s_m);
  const std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - piece_start_s_.begin() - 1));
  s_m = std::min(s_m - piece_start_s_[i], pieces_[i].length_m);
  return i;
}

Pose2 Path::pose_at(double s_m) const {
  const std::size_t i = piece_index(s_m);
  return piece_pose_at(pieces_[i], s_m);
}

double Path::curvature_at(double s_m) const {
  return pieces_[piece_index(s_m)].curvature_per_m;
}

std::vector<Vec2> Path::sample(double step_m) const {
  std::vector<Vec2> points;
  const int n = std::max(1, static_cast<int>(std::ceil(length_m_ / step_m)));
  points.reserve(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) points.push_back(pose_at(length_m_ * i / n).position);
  return points;
}

nlohmann::ordered_json arcline_records(const Path& path) {
  nlohmann::ordered_json records = nlohmann::ordered_json::array();
  for (const PathPiece& piece : path.pieces()) {
    const Pose2 end = piece_pose_at(piece, piece.length_m);
    const bool straight = std::abs(piece.curvature_per_m) < kStraight;
    nlohmann::ordered_json r;
    r["start_pose"] = {piece.start.position.x, piece.start.position.y, piece.start.yaw_rad};
    r["end_pose"] = {end.position.x, end.position.y, end.yaw_rad};
    r["shape"] = straight ? "LSR" : (piece.curvature_per_m > 0 ? "LSL" : "RSR");
    r["radius"] = straight ? 999.999 : 1.0 / std::abs(piece.curvature_per_m);
    r["segment_length"] = straight ? std::vector<double>{0.0, piece.length_m, 0.0}
                                   : std::vector<double>{piece.length_m, 0.0, 0.0};
    records.push_back(std::move(r));
  }
  return records;
}

std::vector<Vec2> buffer_path(const Path& path, double half_width_m, double step_m) {
  const int n = std::max(1, static_cast<int>(std::ceil(path.length_m() / step_m)));
  std::vector<Vec2> right, left;
  for (int i = 0; i <= n; ++i) {
    const Pose2 p = path.pose_at(path.length_m() * i / n);
    const Vec2 normal_left{-std::sin(p.yaw_rad), std::cos(p.yaw_rad)};
    right.push_back(p.position - half_width_m * normal_left);
    left.push_back(p.position + half_width_m * normal_left);
  }
  // Right side forward, then left side backward: counter-clockwise for any heading.
  std::vector<Vec2> polygon = right;
  polygon.insert(polygon.end(), left.rbegin(), left.rend());
  return polygon;
}

}  // namespace covernet::synth
