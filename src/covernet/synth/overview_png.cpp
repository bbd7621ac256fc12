#include "covernet/synth/detail/overview_png.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "covernet/viz/canvas.hpp"

namespace covernet::synth {

using geometry::Vec2;

namespace {

viz::Color rgb(double r, double g, double b) { return {r, g, b, 1.0}; }

// World (metres, y up) to picture (pixels, y down), at `scale` px per metre.
struct Pixels {
  double scale = 1.0, height_m = 0.0;
  viz::Point operator()(Vec2 p) const { return {p.x * scale, (height_m - p.y) * scale}; }
  std::vector<viz::Point> operator()(const std::vector<Vec2>& ps) const {
    std::vector<viz::Point> out;
    out.reserve(ps.size());
    for (const Vec2& p : ps) out.push_back((*this)(p));
    return out;
  }
};

std::vector<Vec2> box(const geometry::Pose2& pose, double length, double width) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Vec2 f{c * 0.5 * length, s * 0.5 * length}, l{-s * 0.5 * width, c * 0.5 * width};
  return {pose.position + f + l, pose.position - f + l, pose.position - f - l, pose.position + f - l};
}

}  // namespace

void write_overview_png(const RoadMap& map, const SceneTracks& tracks, const std::filesystem::path& path,
                        int max_side_px) {
  const Pixels px{max_side_px / std::max(map.width_m, map.height_m), map.height_m};
  const int w = static_cast<int>(std::ceil(map.width_m * px.scale)), h = static_cast<int>(std::ceil(map.height_m * px.scale));
  viz::Canvas canvas(w, h, rgb(0.12, 0.12, 0.14));
  // Map layers, devkit colours where it has them.
  for (const Polygon& p : map.drivable) canvas.polygon(px(p), rgb(0.85, 0.85, 0.85));
  for (const Walkway& wk : map.walkways) canvas.polygon(px(wk.polygon), rgb(0.0, 0.0, 1.0));
  for (const Crosswalk& c : map.crosswalks) canvas.polygon(px(c.polygon), rgb(119 / 255.0, 136 / 255.0, 153 / 255.0));
  for (const MapLane& lane : map.lanes) {
    const viz::Color colour = lane.kind == LaneKind::kConnector ? rgb(0.55, 0.7, 0.55) : rgb(0.5, 0.5, 0.5);
    canvas.polyline(px(lane.path.sample(1.0)), {colour, 0.25 * px.scale, /*dashed=*/false});
  }
  // Tracks, then boxes at the first sample (agents' colours as in the devkit's raster).
  for (const AgentTrack& t : tracks.agents) {
    if (t.kind != AgentKind::kDrivingVehicle && t.kind != AgentKind::kPedestrian) continue;
    const bool pedestrian = t.kind == AgentKind::kPedestrian;
    std::vector<viz::Point> line;
    for (const auto& p : t.poses) line.push_back(px(p.position));
    canvas.polyline(line, {pedestrian ? rgb(1.0, 0.55, 0.0) : rgb(0.85, 0.1, 0.1), (pedestrian ? 0.5 : 0.8) * px.scale,
                           /*dashed=*/false});
  }
  for (const AgentTrack& t : tracks.agents) {
    const viz::Color colour = t.kind == AgentKind::kPedestrian     ? rgb(1.0, 0.55, 0.0)
                              : t.kind == AgentKind::kStaticObject ? rgb(0.6, 0.3, 0.8)
                                                                   : rgb(1.0, 1.0, 0.0);
    canvas.polygon(px(box(t.poses.front(), std::max(t.length_m, 1.0), std::max(t.width_m, 1.0))), colour);
  }
  if (!tracks.ego_poses.empty()) canvas.polygon(px(box(tracks.ego_poses.front(), 4.5, 1.9)), rgb(0.0, 0.8, 0.9));
  canvas.save_png(path);
}

}  // namespace covernet::synth
