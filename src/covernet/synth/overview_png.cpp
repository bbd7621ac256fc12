#include "covernet/synth/detail/overview_png.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "covernet/core/error.hpp"

namespace covernet::synth {

using geometry::Vec2;

namespace {

using Surface = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using Context = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

void path_polygon(cairo_t* cr, const Polygon& polygon) {
  cairo_move_to(cr, polygon.front().x, polygon.front().y);
  for (std::size_t i = 1; i < polygon.size(); ++i) cairo_line_to(cr, polygon[i].x, polygon[i].y);
  cairo_close_path(cr);
}

// Cairo writes through a temporary file and a rename, like every other output.
void save_png(cairo_surface_t* surface, const std::filesystem::path& path) {
  const std::filesystem::path temp = path.string() + ".tmp";
  if (cairo_surface_write_to_png(surface, temp.c_str()) != CAIRO_STATUS_SUCCESS) {
    std::filesystem::remove(temp);
    throw InputError(located(path.string(), "cannot write the PNG (does the folder exist?)"));
  }
  std::filesystem::rename(temp, path);
}

// World (metres, y up) to image (pixels, y down).
void world_transform(cairo_t* cr, double scale_px_per_m, double height_m) {
  cairo_scale(cr, scale_px_per_m, -scale_px_per_m);
  cairo_translate(cr, 0.0, -height_m);
}

void draw_box(cairo_t* cr, const geometry::Pose2& pose, double length, double width) {
  const double c = std::cos(pose.yaw_rad), s = std::sin(pose.yaw_rad);
  const Vec2 f{c * 0.5 * length, s * 0.5 * length}, l{-s * 0.5 * width, c * 0.5 * width};
  path_polygon(cr, {pose.position + f + l, pose.position - f + l, pose.position - f - l, pose.position + f - l});
}

}  // namespace

void write_overview_png(const RoadMap& map, const SceneTracks& tracks, const std::filesystem::path& path,
                        int max_side_px) {
  const double scale = max_side_px / std::max(map.width_m, map.height_m);
  const int w = static_cast<int>(std::ceil(map.width_m * scale)), h = static_cast<int>(std::ceil(map.height_m * scale));
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h), &cairo_surface_destroy);
  Context ctx(cairo_create(surface.get()), &cairo_destroy);
  cairo_t* cr = ctx.get();
  cairo_set_source_rgb(cr, 0.12, 0.12, 0.14);
  cairo_paint(cr);
  world_transform(cr, scale, map.height_m);
  // Map layers, devkit colours where it has them.
  cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
  for (const Polygon& p : map.drivable) {
    path_polygon(cr, p);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.0, 0.0, 1.0);
  for (const Walkway& wk : map.walkways) {
    path_polygon(cr, wk.polygon);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 119 / 255.0, 136 / 255.0, 153 / 255.0);
  for (const Crosswalk& c : map.crosswalks) {
    path_polygon(cr, c.polygon);
    cairo_fill(cr);
  }
  cairo_set_line_width(cr, 0.25);
  for (const MapLane& lane : map.lanes) {
    if (lane.kind == LaneKind::kConnector) cairo_set_source_rgb(cr, 0.55, 0.7, 0.55);
    else cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    const auto points = lane.path.sample(1.0);
    cairo_move_to(cr, points.front().x, points.front().y);
    for (const Vec2& p : points) cairo_line_to(cr, p.x, p.y);
    cairo_stroke(cr);
  }
  // Tracks, then boxes at the first sample (agents' colours as in the devkit's raster).
  for (const AgentTrack& t : tracks.agents) {
    if (t.kind == AgentKind::kDrivingVehicle) cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    else if (t.kind == AgentKind::kPedestrian) cairo_set_source_rgb(cr, 1.0, 0.55, 0.0);
    else continue;
    cairo_set_line_width(cr, t.kind == AgentKind::kPedestrian ? 0.5 : 0.8);
    cairo_move_to(cr, t.poses.front().position.x, t.poses.front().position.y);
    for (const auto& p : t.poses) cairo_line_to(cr, p.position.x, p.position.y);
    cairo_stroke(cr);
  }
  for (const AgentTrack& t : tracks.agents) {
    if (t.kind == AgentKind::kPedestrian) cairo_set_source_rgb(cr, 1.0, 0.55, 0.0);
    else if (t.kind == AgentKind::kStaticObject) cairo_set_source_rgb(cr, 0.6, 0.3, 0.8);
    else cairo_set_source_rgb(cr, 1.0, 1.0, 0.0);
    draw_box(cr, t.poses.front(), std::max(t.length_m, 1.0), std::max(t.width_m, 1.0));
    cairo_fill(cr);
  }
  if (!tracks.ego_poses.empty()) {
    cairo_set_source_rgb(cr, 0.0, 0.8, 0.9);
    draw_box(cr, tracks.ego_poses.front(), 4.5, 1.9);
    cairo_fill(cr);
  }
  cairo_surface_flush(surface.get());
  save_png(surface.get(), path);
}

void write_drivable_mask_png(const RoadMap& map, const std::filesystem::path& path, double resolution_m_per_px) {
  const int w = static_cast<int>(std::ceil(map.width_m / resolution_m_per_px));
  const int h = static_cast<int>(std::ceil(map.height_m / resolution_m_per_px));
  Surface surface(cairo_image_surface_create(CAIRO_FORMAT_A8, w, h), &cairo_surface_destroy);
  Context ctx(cairo_create(surface.get()), &cairo_destroy);
  cairo_t* cr = ctx.get();
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);  // a binary mask
  world_transform(cr, 1.0 / resolution_m_per_px, h * resolution_m_per_px);
  cairo_set_source_rgba(cr, 0, 0, 0, 1.0);
  for (const Polygon& p : map.drivable) {
    path_polygon(cr, p);
    cairo_fill(cr);
  }
  cairo_surface_flush(surface.get());
  save_png(surface.get(), path);
}

}  // namespace covernet::synth
