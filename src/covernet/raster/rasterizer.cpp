#include "covernet/raster/rasterizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>
#include <utility>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/geometry/quaternion.hpp"
#include "covernet/raster/colors.hpp"
#include "covernet/raster/detail/devkit_canvas.hpp"
#include "covernet/raster/detail/exact_warp.hpp"
#include "covernet/raster/detail/label_paint.hpp"
#include "covernet/raster/detail/lane_stroke.hpp"
#include "covernet/raster/detail/polygon_clip.hpp"

namespace covernet::raster {

namespace ns = covernet::data::nuscenes;
using geometry::Vec2;

using detail::canvas_side_m;
using detail::canvas_side_px;
using detail::crop_cols;
using detail::py_int;

namespace {

// A lane or lane connector centerline discretized at the devkit's 1 m.
struct Centerline {
  std::vector<geometry::Pose2> poses;
};

struct MapData {
  ns::MapExpansion map;
  // Indexed as map.elements(kLane) / elements(kLaneConnector).
  std::vector<Centerline> lanes, connectors;
};

// Both centerline layers with their lines, in the devkit's drawing order.
std::array<std::pair<ns::MapLayer, const std::vector<Centerline>*>, 2> centerline_layers(const MapData& data) {
  return {{{ns::MapLayer::kLane, &data.lanes}, {ns::MapLayer::kLaneConnector, &data.connectors}}};
}

constexpr double kLaneDiscretizationM = 1.0;  // draw_lanes_in_agent_frame's discretization
constexpr double kLaneRadiusM = 50.0;         // its query radius
constexpr int kLaneThicknessPx = 5;           // its cv2.line thickness

// The devkit's polygon layers in its drawing order, each with its 8-bit colour.
struct PolygonLayer {
  ns::MapLayer layer;
  std::array<std::uint8_t, 3> color;
};
constexpr PolygonLayer kPolygonLayers[3] = {{ns::MapLayer::kDrivableArea, truncate_to_u8(kDrivableAreaColor)},
                                            {ns::MapLayer::kPedCrossing, truncate_to_u8(kPedCrossingColor)},
                                            {ns::MapLayer::kWalkway, truncate_to_u8(kWalkwayColor)}};

std::shared_ptr<const MapData> load_map_data(const std::filesystem::path& dataroot, const std::string& name) {
  auto data = std::make_shared<MapData>();
  data->map = ns::MapExpansion::load(dataroot, safe_file_stem(name, "map name", "raster"));
  for (auto [layer, out] : {std::pair{ns::MapLayer::kLane, &data->lanes},
                            std::pair{ns::MapLayer::kLaneConnector, &data->connectors}}) {
    const auto& elements = data->map.elements(layer);
    out->resize(elements.size());
    for (std::size_t i = 0; i < elements.size(); ++i) {
      (*out)[i].poses = data->map.lane_centerline(elements[i].token, kLaneDiscretizationM);
    }
  }
  return data;
}

// The agents and their history as the devkit draws them: instances in the sample's
// annotation order, each with its past (oldest first) and then its present annotation.
struct AgentTrack {
  bool is_target = false;
  ns::RecordIndex category = ns::kNoRecord;
  std::vector<ns::RecordIndex> annotations;  // oldest first, present last
};

// The drawn 8-bit colour of a pixel inside a box or line, unrotated.
cv::Scalar scalar_u8(const Rgb& c) {
  const auto t = truncate_to_u8(c);
  return cv::Scalar(t[0], t[1], t[2]);
}

double annotation_yaw(const ns::AnnotationRecord& a) {
  return geometry::quaternion_yaw(geometry::Quaternion::from_wxyz(a.rotation));
}

// numpy's round (half to even) under the default rounding mode.
int round_half_even(double v) { return static_cast<int>(std::nearbyint(v)); }

// Per thread: the devkit's float64 canvas and the layer masks (reused, never shared).
struct Scratch {
  detail::IndexedCanvas canvas;  // the devkit's side x side float64 canvas, as colour indices
  cv::Mat agents_u8;
  cv::Mat mask;           // side x side, CV_8U (parity) or rows x cols (fast)
  cv::Mat layer_u8[4];    // crops of the static layers, CV_8UC3
  cv::Mat gray;
  cv::Mat labels;         // fast path: the map's label image, rows x cols, CV_8U
  std::vector<std::vector<cv::Point>> rings, holes;
  std::vector<Vec2> points, clipped;  // one ring on its way to pixels
  std::vector<Vec2> lane_run;         // fast path: one run of lane segments of one label (px)
  std::vector<Vec2> lane_merged;      // fast path: that run with its collinear points merged
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// combinators.add_foreground_to_image in place: where the foreground's grey value
// (cv2.COLOR_BGR2GRAY of the RGB array, as the devkit calls it) is > 0 it replaces the
// base.
void add_foreground(cv::Mat& base, const cv::Mat& fg, cv::Mat& gray) {
  cv::cvtColor(fg, gray, cv::COLOR_BGR2GRAY);
  fg.copyTo(base, gray);  // copyTo's mask: non-zero grey
}

// ---------------------------------------------------------------------------------------
// Devkit-parity path, its geometry: the devkit's side x side canvas around the agent,
// the map patch on it and the rotation of the drawn layers.

// The agent (global frame), the canvas and the crop the devkit keeps (utils.get_crops).
struct ParityCanvas {
  double x = 0.0, y = 0.0, yaw = 0.0;
  double side_m = 0.0;
  int side = 0;        // pixels
  int c0 = 0, c1 = 0;  // the crop's first column and one past its last
  int rows = 0;        // the crop's rows: 0 .. rows
  double resolution_m_per_px = 0.0;
};

ParityCanvas parity_canvas(const RasterOptions& p, const ns::AnnotationRecord& ann) {
  ParityCanvas g;
  g.x = ann.translation[0];
  g.y = ann.translation[1];
  g.yaw = annotation_yaw(ann);
  g.side_m = canvas_side_m(p);
  g.side = canvas_side_px(p);
  std::tie(g.c0, g.c1) = crop_cols(p, g.side);
  g.rows = p.rows();
  g.resolution_m_per_px = p.resolution_m_per_px;
  return g;
}

// get_map_mask's geometry for the patch (x, y, side_m, side_m) at the agent's angle:
// shapely.affinity.rotate(geom, -patch_angle, origin=(x, y)) with the matrix as shapely
// builds it, the shift to the patch centre, the scale to canvas pixels, np.round.
class PatchTransform {
 public:
  explicit PatchTransform(const ParityCanvas& g)
      : x_(g.x), y_(g.y), half_(g.side_m / 2.0), scale_(g.side / g.side_m) {  // canvas_h / patch_h
    const double patch_angle_deg = angle_of_rotation(correct_yaw(g.yaw)) * 180 / std::numbers::pi;
    const double rot_rad = -patch_angle_deg * std::numbers::pi / 180.0;
    cosp_ = std::cos(rot_rad), sinp_ = std::sin(rot_rad);
    if (std::abs(cosp_) < 2.5e-16) cosp_ = 0.0;
    if (std::abs(sinp_) < 2.5e-16) sinp_ = 0.0;
    xoff_ = x_ - x_ * cosp_ + y_ * sinp_;
    yoff_ = y_ - x_ * sinp_ - y_ * cosp_;
  }
  // The patch rotated into the global frame: its bounding box for the index query.
  ns::Box query_box() const {
    const double reach = half_ * (std::abs(cosp_) + std::abs(sinp_)) + 1.0;
    return {x_ - reach, y_ - reach, x_ + reach, y_ + reach};
  }
  // A global ring rotated and shifted into patch coordinates (the agent at 0, 0).
  void to_local(const std::vector<Vec2>& ring, std::vector<Vec2>& out) const {
    out.clear();
    for (const Vec2& q : ring) {
      const double rx = cosp_ * q.x + (-sinp_) * q.y + xoff_;  // a*x + b*y + xoff
      const double ry = sinp_ * q.x + cosp_ * q.y + yoff_;
      out.push_back({1.0 * rx + 0.0 * ry + (-x_), 0.0 * rx + 1.0 * ry + (-y_)});
    }
  }
  bool contains(const std::vector<Vec2>& local) const {
    return std::all_of(local.begin(), local.end(), [&](const Vec2& q) {
      return q.x >= -half_ && q.x <= half_ && q.y >= -half_ && q.y <= half_;
    });
  }
  void clip(const std::vector<Vec2>& local, std::vector<Vec2>& out) const {
    detail::clip_ring_to_box(local, -half_, -half_, half_, half_, out);
  }
  void to_pixels(const std::vector<Vec2>& clipped, std::vector<cv::Point>& out) const {
    out.clear();
    for (const Vec2& q : clipped) {
      const double tx = 1.0 * q.x + 0.0 * q.y + half_;  // affine_transform(trans_x, trans_y)
      const double ty = 0.0 * q.x + 1.0 * q.y + half_;
      out.emplace_back(round_half_even(scale_ * tx + 0.0 * ty + 0.0), round_half_even(0.0 * tx + scale_ * ty + 0.0));
    }
  }

 private:
  double x_, y_, half_, scale_;
  double cosp_ = 0.0, sinp_ = 0.0, xoff_ = 0.0, yoff_ = 0.0;
};

// One map polygon filled into s.mask (1 inside).
void fill_parity_polygon(const PatchTransform& patch, const ns::MapPolygon& poly, Scratch& s) {
  patch.to_local(poly.exterior, s.points);
  patch.clip(s.points, s.clipped);
  if (s.clipped.size() < 3) return;
  s.rings.resize(1);
  patch.to_pixels(s.clipped, s.rings[0]);
  // A hole that crosses the patch's edge becomes part of shapely's clipped exterior
  // (its edge pixels are then filled, not cleared): draw it in the exterior's
  // fillPoly call, whose even-odd spans are those of the merged ring. Holes wholly
  // inside stay interiors, cleared afterwards as the devkit does.
  s.holes.clear();
  for (const auto& hole : poly.holes) {
    patch.to_local(hole, s.points);
    const bool inside = patch.contains(s.points);
    patch.clip(s.points, s.clipped);
    if (s.clipped.size() < 3) continue;
    auto& dst = inside ? s.holes : s.rings;
    dst.emplace_back();
    patch.to_pixels(s.clipped, dst.back());
  }
  cv::fillPoly(s.mask, s.rings, cv::Scalar(1));
  if (!s.holes.empty()) cv::fillPoly(s.mask, s.holes, cv::Scalar(0));
}

// mask[::-1, :] (the map's y axis points up), cropped, coloured.
void crop_flipped_mask(const cv::Mat& mask, const ParityCanvas& g, const std::array<std::uint8_t, 3>& color,
                       cv::Mat& layer_img) {
  layer_img.create(g.rows, g.c1 - g.c0, CV_8UC3);
  for (int r = 0; r < g.rows; ++r) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(g.side - 1 - r) + g.c0;
    std::uint8_t* o = layer_img.ptr<std::uint8_t>(r);
    for (int c = 0; c < g.c1 - g.c0; ++c) {
      const bool on = m[c] != 0;
      o[3 * c + 0] = on ? color[0] : 0;
      o[3 * c + 1] = on ? color[1] : 0;
      o[3 * c + 2] = on ? color[2] : 0;
    }
  }
}

// get_map_mask of one polygon layer, flipped, cropped and coloured into `layer_img`.
void draw_parity_polygon_layer(const ParityCanvas& g, const PatchTransform& patch, const ns::MapExpansion& map,
                               const PolygonLayer& layer, Scratch& s, cv::Mat& layer_img) {
  s.mask.create(g.side, g.side, CV_8U);
  s.mask.setTo(0);
  for (std::uint32_t e : map.records_in_box(layer.layer, patch.query_box(), ns::QueryMode::kBoundsOverlap)) {
    for (std::uint32_t pi : map.elements(layer.layer)[e].polygons) fill_parity_polygon(patch, map.polygons()[pi], s);
  }
  crop_flipped_mask(s.mask, g, layer.color, layer_img);
}

// The rotation both float64 layers get: about the canvas centre, onto +y.
cv::Mat parity_rotation(const ParityCanvas& g) {
  return cv::getRotationMatrix2D(cv::Point2f(static_cast<float>(g.side / 2.0), static_cast<float>(g.side / 2.0)),
                                 angle_of_rotation(g.yaw) * 180 / std::numbers::pi, 1);
}

// Draws only what can reach the `source` pixels the crop reads (skipping the rest is
// exact: a primitive changes no pixel outside its bounding box), and records where it drew.
template <class Draw>
void draw_if_seen(detail::IndexedCanvas& canvas, const cv::Rect& source, cv::Rect bounds, int pad, Draw&& draw) {
  bounds = cv::Rect(bounds.x - pad, bounds.y - pad, bounds.width + 2 * pad, bounds.height + 2 * pad);
  if ((bounds & source).empty()) return;
  draw();
  canvas.mark(bounds);
}

// draw_lanes_in_agent_frame: 5 px centerline segments coloured by color_by_yaw.
void draw_parity_lanes(const ParityCanvas& g, const MapData& data, const cv::Rect& source,
                       detail::IndexedCanvas& canvas) {
  const int centre = py_int(g.side / 2.0);
  const ns::Box box{g.x - kLaneRadiusM, g.y - kLaneRadiusM, g.x + kLaneRadiusM, g.y + kLaneRadiusM};
  auto pixel = [&](const geometry::Pose2& q) {
    const double col = (q.position.x - g.x) / g.resolution_m_per_px;
    const double row = -(q.position.y - g.y) / g.resolution_m_per_px;
    return cv::Point(py_int(centre + col), py_int(centre + row));
  };
  for (auto [layer, lines] : centerline_layers(data)) {
    for (std::uint32_t e : data.map.records_in_box(layer, box, ns::QueryMode::kIntersects)) {
      const auto& poses = (*lines)[e].poses;
      for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
        const cv::Point a = pixel(poses[i]), b = pixel(poses[i + 1]);
        const cv::Rect bounds(cv::Point(std::min(a.x, b.x), std::min(a.y, b.y)),
                              cv::Point(std::max(a.x, b.x) + 1, std::max(a.y, b.y) + 1));
        draw_if_seen(canvas, source, bounds, kLaneThicknessPx, [&] {
          cv::line(canvas.ids(), a, b, cv::Scalar(canvas.add_color(color_by_yaw(g.yaw, poses[i].yaw_rad))),
                   kLaneThicknessPx);
        });
      }
    }
  }
}

// An agent's box on the canvas: np.intp(cv2.boxPoints(...)) of its rotated rectangle.
std::vector<std::vector<cv::Point>> parity_box(const ParityCanvas& g, const ns::AnnotationRecord& a) {
  const double centre = g.side / 2.0;
  const double res = g.resolution_m_per_px;
  const int row = py_int(centre + (-(a.translation[1] - g.y) / res));
  const int col = py_int(centre + (a.translation[0] - g.x) / res);
  const double width = a.size_m[0] / res, length = a.size_m[1] / res;
  const cv::RotatedRect rect(cv::Point2f(static_cast<float>(col), static_cast<float>(row)),
                             cv::Size2f(static_cast<float>(length), static_cast<float>(width)),
                             static_cast<float>(-annotation_yaw(a) * 180 / std::numbers::pi));
  cv::Point2f corners[4];
  rect.points(corners);
  std::vector<std::vector<cv::Point>> box(1);
  for (const auto& c : corners) box[0].emplace_back(static_cast<int>(c.x), static_cast<int>(c.y));
  return box;
}

// ---------------------------------------------------------------------------------------
// Fast path, its geometry: everything drawn straight into the agent frame at the
// output's size, 8-bit, only what is in view. Pixel-centre coordinates: the agent at
// (row, col) = (ahead / res, left / res); agent-frame (x right, y forward) lands at
// col = (left + x) / res, row = (ahead - y) / res.

constexpr int kShift = 4;  // sub-pixel bits of the OpenCV primitives
constexpr double kOne = 1 << kShift;

// A point in pixels as OpenCV's fixed point with kShift fractional bits.
cv::Point fixed_point(const Vec2& q) {
  return cv::Point(static_cast<int>(std::lround(q.x * kOne)), static_cast<int>(std::lround(q.y * kOne)));
}

struct FastView {
  double x0 = 0.0, y0 = 0.0, yaw = 0.0;  // the agent, global frame
  double fx = 0.0, fy = 0.0;             // its forward direction
  double inv_res = 0.0, col0 = 0.0, row0 = 0.0;
  int rows = 0, cols = 0;
  ns::Box view;                                   // in the global frame, with a margin for line widths
  double lo_x = 0.0, lo_y = 0.0, hi_x = 0.0, hi_y = 0.0;  // clip rectangle, px

  // A global point in output pixels.
  Vec2 to_px(double gx, double gy) const {
    const double dx = gx - x0, dy = gy - y0;
    const double ax = dx * fy - dy * fx;  // right
    const double ay = dx * fx + dy * fy;  // forward
    return Vec2{col0 + ax * inv_res, row0 - ay * inv_res};
  }
  // Whether segment a-b (pixels) lies wholly beyond one side of the clip rectangle.
  bool outside(const Vec2& a, const Vec2& b) const {
    return (a.x < lo_x && b.x < lo_x) || (a.x > hi_x && b.x > hi_x) || (a.y < lo_y && b.y < lo_y) ||
           (a.y > hi_y && b.y > hi_y);
  }
};

FastView fast_view(const RasterOptions& p, const ns::AnnotationRecord& ann, int rows, int cols) {
  FastView v;
  v.x0 = ann.translation[0], v.y0 = ann.translation[1];
  v.yaw = annotation_yaw(ann);
  v.fx = std::cos(v.yaw), v.fy = std::sin(v.yaw);
  v.inv_res = 1.0 / p.resolution_m_per_px;
  v.col0 = p.left_m * v.inv_res, v.row0 = p.ahead_m * v.inv_res;
  v.rows = rows, v.cols = cols;
  ns::Box view{1e300, 1e300, -1e300, -1e300};
  for (double ax : {-p.left_m, p.right_m}) {
    for (double ay : {-p.behind_m, p.ahead_m}) {
      const double gx = v.x0 + ax * v.fy + ay * v.fx, gy = v.y0 - ax * v.fx + ay * v.fy;
      view.x_min = std::min(view.x_min, gx), view.x_max = std::max(view.x_max, gx);
      view.y_min = std::min(view.y_min, gy), view.y_max = std::max(view.y_max, gy);
    }
  }
  const double margin_m = 1.0 + 4 * p.resolution_m_per_px;
  v.view = {view.x_min - margin_m, view.y_min - margin_m, view.x_max + margin_m, view.y_max + margin_m};
  v.lo_x = -4.0, v.lo_y = -4.0, v.hi_x = cols + 3.0, v.hi_y = rows + 3.0;
  return v;
}

// The fast path's map labels: 0 none, 1..3 drivable / ped_crossing / walkway, then lane
// colours by hue bin.
constexpr int kFirstLaneLabel = 4;
constexpr int kLaneHueBins = 256 - kFirstLaneLabel;

const std::array<std::array<std::uint8_t, 3>, 256>& label_palette() {
  static const auto palette = [] {
    std::array<std::array<std::uint8_t, 3>, 256> p{};
    for (int i = 0; i < 3; ++i) p[i + 1] = kPolygonLayers[i].color;
    for (int b = 0; b < kLaneHueBins; ++b) {
      const Rgb n = hsv_to_rgb({static_cast<double>(b) / kLaneHueBins, 1., 1.});
      p[kFirstLaneLabel + b] = truncate_to_u8({n[0] * 255, n[1] * 255, n[2] * 255});
    }
    return p;
  }();
  return palette;
}

// The label of color_by_yaw's hue for a lane pose.
int lane_label(double agent_yaw_rad, double lane_yaw_rad) {
  constexpr double kPi = std::numbers::pi;
  const double hue = (data::nuscenes::devkit_angle_diff(agent_yaw_rad, lane_yaw_rad, 2 * kPi) + kPi) / (2 * kPi);
  // The nearest bin; hue 1 is hue 0. Hues k / 252 (0, 1/4, 1/2, 3/4 among them) are exact.
  return kFirstLaneLabel + static_cast<int>(std::lround(hue * kLaneHueBins)) % kLaneHueBins;
}

// A global ring in fixed-point pixels, clipped to the view; false when nothing is left.
bool ring_to_fixed(const FastView& v, const std::vector<Vec2>& ring, Scratch& s, std::vector<cv::Point>& pts) {
  s.points.clear();
  for (const Vec2& q : ring) s.points.push_back(v.to_px(q.x, q.y));
  detail::clip_ring_to_box(s.points, v.lo_x, v.lo_y, v.hi_x, v.hi_y, s.clipped);
  pts.clear();
  for (const Vec2& q : s.clipped) pts.push_back(fixed_point(q));
  return pts.size() >= 3;
}

// Whether a polygon of `records` with holes is in view.
bool holes_in_view(const FastView& v, const ns::MapExpansion& map, ns::MapLayer layer,
                   const std::vector<std::uint32_t>& records) {
  bool any = false;
  for (std::uint32_t e : records) {
    for (std::uint32_t pi : map.elements(layer)[e].polygons) {
      const auto& poly = map.polygons()[pi];
      any |= !poly.holes.empty() && poly.bounds.overlaps(v.view);
    }
  }
  return any;
}

// Single-channel images made by create() are continuous: one memset, one loop. (Mat::setTo
// took ~1 instruction a byte here, ~5% of the fast render, most of it the masked form.)
void clear_u8(cv::Mat& m) { std::memset(m.data, 0, m.total()); }
void overlay_label(cv::Mat& labels, const cv::Mat& mask, std::uint8_t label) {
  std::uint8_t* l = labels.data;
  const std::uint8_t* m = mask.data;
  for (std::size_t i = 0, n = labels.total(); i < n; ++i) l[i] = m[i] != 0 ? label : l[i];
}

// Polygon layer `li` into the label image s.labels as label li + 1, over the layers
// before it (as Rasterizer.combine's foreground: no layer colour is black). A layer with
// holes is filled as its own mask first (exteriors, then holes cleared, as the devkit's
// mask), so that its holes show the layers below.
void fill_fast_polygon_layer(const FastView& v, const ns::MapExpansion& map, int li, Scratch& s) {
  const ns::MapLayer layer = kPolygonLayers[li].layer;
  const auto records = map.records_in_box(layer, v.view, ns::QueryMode::kBoundsOverlap);
  const bool any_holes = holes_in_view(v, map, layer, records);
  cv::Mat* target_img = &s.labels;
  if (any_holes) {
    s.mask.create(v.rows, v.cols, CV_8U);
    clear_u8(s.mask);
    target_img = &s.mask;
  }
  const cv::Scalar on(li + 1);
  for (std::uint32_t e : records) {
    for (std::uint32_t pi : map.elements(layer)[e].polygons) {
      const ns::MapPolygon& poly = map.polygons()[pi];
      if (!poly.bounds.overlaps(v.view)) continue;
      s.rings.resize(1);
      if (!ring_to_fixed(v, poly.exterior, s, s.rings[0])) continue;
      cv::fillPoly(*target_img, s.rings, on, cv::LINE_8, kShift);
      for (const auto& hole : poly.holes) {
        if (ring_to_fixed(v, hole, s, s.rings[0])) cv::fillPoly(*target_img, s.rings, cv::Scalar(0), cv::LINE_8, kShift);
      }
    }
  }
  if (any_holes) overlay_label(s.labels, s.mask, static_cast<std::uint8_t>(li + 1));
}

// Lanes and lane connectors: 5 px centerlines coloured by heading relative to the agent
// (the hue of color_by_yaw, binned to kLaneHueBins levels: at most ~3 levels of 255 off),
// each drawn as capsules about its segments (detail/lane_stroke.hpp) at the radius that
// best matches OpenCV's 5 px line. Consecutive drawn segments of one label are one run.
void draw_fast_lanes(const FastView& v, const MapData& data, cv::Mat& labels, std::vector<Vec2>& run,
                     std::vector<Vec2>& merged) {
  int run_label = -1;
  auto flush = [&] {
    if (run.size() >= 2) {
      detail::merge_collinear(run, detail::kLaneMergeTolerancePx, merged);
      detail::stroke_polyline(labels, merged, detail::kCvLine5pxRadiusPx, static_cast<std::uint8_t>(run_label));
    }
    run.clear();
  };
  for (auto [layer, lines] : centerline_layers(data)) {
    for (std::uint32_t e : data.map.records_in_box(layer, v.view, ns::QueryMode::kBoundsOverlap)) {
      const auto& poses = (*lines)[e].poses;
      if (poses.size() < 2) continue;
      Vec2 a = v.to_px(poses[0].position.x, poses[0].position.y);
      for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
        const Vec2 b = v.to_px(poses[i + 1].position.x, poses[i + 1].position.y);
        if (v.outside(a, b)) {
          flush();
        } else {
          const int label = lane_label(v.yaw, poses[i].yaw_rad);
          if (label != run_label) flush();
          if (run.empty()) run.push_back(a);
          run.push_back(b);
          run_label = label;
        }
        a = b;
      }
      flush();
    }
  }
}

// An agent's box from its size and yaw, in fixed-point output pixels.
void fast_box(const FastView& v, const ns::AnnotationRecord& a, cv::Point (&corners)[4]) {
  const double half_w = a.size_m[0] / 2, half_l = a.size_m[1] / 2;
  const double cx = a.translation[0], cy = a.translation[1];
  const double a_yaw = annotation_yaw(a);
  const double ux = std::cos(a_yaw), uy = std::sin(a_yaw);  // along the length
  const double vx = -uy, vy = ux;                            // along the width
  const double sl[4] = {1, 1, -1, -1}, sw[4] = {1, -1, -1, 1};
  for (int k = 0; k < 4; ++k) {
    corners[k] = fixed_point(v.to_px(cx + sl[k] * half_l * ux + sw[k] * half_w * vx,
                                     cy + sl[k] * half_l * uy + sw[k] * half_w * vy));
  }
}

// Whether a box (fixed-point corners) lies wholly beyond one side of the image, with 2 px
// to spare: skipping it changes no pixel (a fill stays within its corners' bounding box).
// The distance test before it keeps a circle around the agent, ~3x the image's area; on
// mini_train this took ~10% off the agents' fills.
bool off_image(const cv::Point (&corners)[4], const FastView& v) {
  constexpr int kMargin = 2 << kShift;
  const int lo = -kMargin, hi_x = (v.cols << kShift) + kMargin, hi_y = (v.rows << kShift) + kMargin;
  bool left = true, right = true, above = true, below = true;
  for (const cv::Point& c : corners) {
    left &= c.x < lo, right &= c.x > hi_x, above &= c.y < lo, below &= c.y > hi_y;
  }
  return left || right || above || below;
}

}  // namespace

struct Rasterizer::Impl {
  const ns::Tables& tables;
  ns::PredictHelper helper;
  mutable std::mutex maps_mutex;
  mutable std::map<std::string, std::shared_ptr<const MapData>> maps;

  explicit Impl(const ns::Tables& t) : tables(t), helper(t) {}

  std::shared_ptr<const MapData> map_data(const std::string& name) const {
    std::lock_guard lock(maps_mutex);
    auto& slot = maps[name];
    if (!slot) slot = load_map_data(tables.dataroot(), name);
    return slot;
  }

  std::vector<AgentTrack> tracks(ns::RecordIndex target, double history_s) const {
    const auto& target_ann = tables.sample_annotation[target];
    std::vector<AgentTrack> out;
    for (ns::RecordIndex a : tables.annotations_of_sample(target_ann.sample)) {
      AgentTrack t;
      const auto& ann = tables.sample_annotation[a];
      t.is_target = ann.instance == target_ann.instance;
      t.category = tables.instance[ann.instance].category;
      t.annotations = helper.past(a, history_s);
      std::reverse(t.annotations.begin(), t.annotations.end());
      t.annotations.push_back(a);
      out.push_back(std::move(t));
    }
    return out;
  }

  Rgb track_color(const AgentTrack& t, ns::RecordIndex annotation) const {
    if (t.is_target) return kTargetAgentColor;
    const std::string& name = tables.category[t.category].name;
    const auto c = default_agent_color(name);
    if (!c) {
      throw InputError("sample_annotation " + tables.sample_annotation[annotation].token.str() + ": category '" +
                       name + "' has no agent colour (the devkit's default_colors knows vehicle, object, human, "
                       "animal)");
    }
    return *c;
  }

  // The colour of box i of a track: its agent's, faded with age (the present box unfaded).
  Rgb box_color(const AgentTrack& t, int i, FadeMode fade) const {
    const int n = static_cast<int>(t.annotations.size());
    const Rgb color = track_color(t, t.annotations[i]);
    return n > 1 ? fade_color(color, i, n - 1, fade) : color;
  }

  void render_parity(const RasterOptions& p, ns::RecordIndex target, cv::Mat& out) const;
  void draw_parity_agents(const RasterOptions& p, ns::RecordIndex target, const ParityCanvas& g,
                          const cv::Rect& source, detail::IndexedCanvas& canvas) const;
  void render_fast(const RasterOptions& p, ns::RecordIndex target, cv::Mat& out) const;
  void draw_fast_agents(const RasterOptions& p, ns::RecordIndex target, const FastView& v, cv::Mat& out) const;
};

// ---------------------------------------------------------------------------------------
// Devkit-parity path: StaticLayerRasterizer + AgentBoxesWithFadedHistory + Rasterizer,
// step by step on the devkit's side x side canvas.
void Rasterizer::Impl::render_parity(const RasterOptions& p, ns::RecordIndex target, cv::Mat& out) const {
  Scratch& s = scratch();
  const auto& ann = tables.sample_annotation[target];
  const ParityCanvas g = parity_canvas(p, ann);
  const auto data = map_data(tables.map_name_of_sample(ann.sample));
  // Map layers: get_map_mask(patch (x, y, side_m, side_m), angle).
  const PatchTransform patch(g);
  for (int li = 0; li < 3; ++li) draw_parity_polygon_layer(g, patch, data->map, kPolygonLayers[li], s, s.layer_u8[li]);
  // warpAffine then the crop and astype('uint8'), computed for the crop's pixels only.
  const cv::Mat rotation = parity_rotation(g);
  const cv::Rect source = detail::warp_source_rect(rotation, g.c0, g.c1, g.rows, g.side);
  // Lanes: draw_lanes_in_agent_frame, rotated.
  s.canvas.reset(g.side);
  draw_parity_lanes(g, *data, source, s.canvas);
  detail::warp_crop_u8(s.canvas, rotation, g.c0, g.c1, g.rows, s.layer_u8[3]);
  // Rasterizer.combine(drivable, ped_crossing, walkway, lanes) over black.
  out.setTo(cv::Scalar::all(0));
  for (int li = 0; li < 4; ++li) add_foreground(out, s.layer_u8[li], s.gray);
  // Agents: AgentBoxesWithFadedHistory, rotated.
  s.canvas.reset(g.side);
  draw_parity_agents(p, target, g, source, s.canvas);
  detail::warp_crop_u8(s.canvas, rotation, g.c0, g.c1, g.rows, s.agents_u8);
  // InputRepresentation: Rasterizer.combine([static, agents]); the static image is already
  // over black, so only the agents' overlay remains.
  add_foreground(out, s.agents_u8, s.gray);
}

void Rasterizer::Impl::draw_parity_agents(const RasterOptions& p, ns::RecordIndex target, const ParityCanvas& g,
                                          const cv::Rect& source, detail::IndexedCanvas& canvas) const {
  for (const AgentTrack& t : tracks(target, p.history_s)) {
    for (int i = 0; i < static_cast<int>(t.annotations.size()); ++i) {
      const auto box = parity_box(g, tables.sample_annotation[t.annotations[i]]);
      const Rgb color = box_color(t, i, p.fade);
      draw_if_seen(canvas, source, cv::boundingRect(box[0]), 2,
                   [&] { cv::fillPoly(canvas.ids(), box, cv::Scalar(canvas.add_color(color))); });
    }
  }
}

// ---------------------------------------------------------------------------------------
// Fast path (see FastView): the map as one 8-bit label image (single-channel OpenCV
// fills are memsets): 0 none, 1..3 the polygon layers, kFirstLaneLabel.. lane colours by
// hue bin, each layer overwriting the ones before it; then the labels painted; then the
// agents on top.
void Rasterizer::Impl::render_fast(const RasterOptions& p, ns::RecordIndex target, cv::Mat& out) const {
  Scratch& s = scratch();
  const auto& ann = tables.sample_annotation[target];
  const FastView v = fast_view(p, ann, out.rows, out.cols);
  const auto data = map_data(tables.map_name_of_sample(ann.sample));
  s.labels.create(v.rows, v.cols, CV_8U);
  clear_u8(s.labels);
  for (int li = 0; li < 3; ++li) fill_fast_polygon_layer(v, data->map, li, s);
  draw_fast_lanes(v, *data, s.labels, s.lane_run, s.lane_merged);
  static const detail::LabelPainter painter(label_palette());
  painter.paint(s.labels, out);
  draw_fast_agents(p, target, v, out);
}

// Agents: boxes from size and yaw, history oldest first, present last, on top of the map.
void Rasterizer::Impl::draw_fast_agents(const RasterOptions& p, ns::RecordIndex target, const FastView& v,
                                        cv::Mat& out) const {
  const double view_radius_m = std::hypot(std::max(p.left_m, p.right_m), std::max(p.ahead_m, p.behind_m));
  cv::Point corners[4];
  for (const AgentTrack& t : tracks(target, p.history_s)) {
    for (int i = 0; i < static_cast<int>(t.annotations.size()); ++i) {
      const auto& a = tables.sample_annotation[t.annotations[i]];
      const double half_w = a.size_m[0] / 2, half_l = a.size_m[1] / 2;
      if (std::hypot(a.translation[0] - v.x0, a.translation[1] - v.y0) > view_radius_m + half_w + half_l + 1.0) {
        continue;
      }
      const Rgb color = box_color(t, i, p.fade);  // before any skip: an unknown category fails alike
      fast_box(v, a, corners);
      if (off_image(corners, v)) continue;
      cv::fillConvexPoly(out, corners, 4, scalar_u8(color), cv::LINE_8, kShift);
    }
  }
}

// ---------------------------------------------------------------------------------------

Rasterizer::Rasterizer(const ns::Tables& tables, RasterOptions params)
    : params_(params), impl_(std::make_unique<Impl>(tables)) {
  if (const std::string why = params_.validate(); !why.empty()) throw InputError("raster parameters: " + why);
}
Rasterizer::~Rasterizer() = default;
Rasterizer::Rasterizer(Rasterizer&&) noexcept = default;
Rasterizer& Rasterizer::operator=(Rasterizer&&) noexcept = default;

Image Rasterizer::render(const std::string& agent_token) const {
  Image image;
  image.rows = params_.rows();
  image.cols = params_.cols();
  image.rgb.resize(static_cast<std::size_t>(image.rows) * static_cast<std::size_t>(image.cols) * 3);
  render_into(agent_token, image.rgb);
  return image;
}

void Rasterizer::render_into(const std::string& agent_token, std::span<std::uint8_t> rgb) const {
  render_with(params_, agent_token, rgb);
}

void Rasterizer::render_into(const std::string& agent_token, std::span<std::uint8_t> rgb, double history_s) const {
  if (!(history_s >= 0.0) || !std::isfinite(history_s)) {
    throw std::invalid_argument("Rasterizer::render_into: history_s = " + std::to_string(history_s) +
                                ": must be finite and >= 0");
  }
  RasterOptions p = params_;
  p.history_s = history_s;
  render_with(p, agent_token, rgb);
}

void Rasterizer::render_with(const RasterOptions& p, const std::string& agent_token, std::span<std::uint8_t> rgb) const {
  const std::size_t need = static_cast<std::size_t>(p.rows()) * static_cast<std::size_t>(p.cols()) * 3;
  if (rgb.size() != need) {
    throw std::invalid_argument("Rasterizer::render_into: buffer of " + std::to_string(rgb.size()) +
                                " bytes, need rows * cols * 3 = " + std::to_string(need));
  }
  const ns::RecordIndex target = impl_->helper.annotation(agent_token);  // InputError when unknown
  cv::Mat out(p.rows(), p.cols(), CV_8UC3, rgb.data());
  if (p.devkit_parity) {
    impl_->render_parity(p, target, out);
  } else {
    impl_->render_fast(p, target, out);
  }
}

}  // namespace covernet::raster
