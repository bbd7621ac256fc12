#include "covernet/raster/rasterizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/geometry/quaternion.hpp"
#include "covernet/raster/colors.hpp"
#include "covernet/raster/detail/exact_warp.hpp"
#include "covernet/raster/detail/polygon_clip.hpp"

namespace covernet::raster {

namespace ns = covernet::data::nuscenes;
using geometry::Vec2;

std::optional<FadeMode> parse_fade_mode(std::string_view text) {
  if (text == "value") return FadeMode::kValue;
  if (text == "saturation") return FadeMode::kSaturation;
  return std::nullopt;
}

std::string_view fade_mode_name(FadeMode mode) {
  return mode == FadeMode::kValue ? "value" : "saturation";
}

// Python's int() of a float (truncation towards zero), as the devkit sizes its images.
static int py_int(double v) { return static_cast<int>(std::trunc(v)); }

int RasterParams::rows() const { return py_int((meters_ahead + meters_behind) / resolution_m); }
int RasterParams::cols() const { return py_int((meters_left + meters_right) / resolution_m); }

namespace {

// The devkit's intermediate square canvas: side 2 * max(extent) metres.
double canvas_side_m(const RasterParams& p) {
  return 2 * std::max({p.meters_ahead, p.meters_behind, p.meters_left, p.meters_right});
}
int canvas_side_px(const RasterParams& p) { return py_int(canvas_side_m(p) / p.resolution_m); }
// utils.get_crops: the first column of the crop in the canvas, and one past its last.
std::pair<int, int> crop_cols(const RasterParams& p, int side_px) {
  return {py_int(side_px / 2.0 - (p.meters_left / p.resolution_m)),
          py_int(side_px / 2.0 + (p.meters_right / p.resolution_m))};
}

}  // namespace

std::string RasterParams::validate() const {
  std::ostringstream e;
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(resolution_m) || !(resolution_m > 0.0)) {
    e << "resolution_m = " << resolution_m << ": must be a positive number";
  } else if (!finite(meters_ahead) || !finite(meters_behind) || !finite(meters_left) || !finite(meters_right) ||
             meters_ahead < 0 || meters_behind < 0 || meters_left < 0 || meters_right < 0) {
    e << "meters_ahead/behind/left/right = " << meters_ahead << "/" << meters_behind << "/" << meters_left << "/"
      << meters_right << ": must be finite and >= 0";
  } else if (rows() < 1 || cols() < 1 || rows() > 8192 || cols() > 8192) {
    e << "raster of " << rows() << " x " << cols() << " pixels (extent / resolution_m): must be 1..8192 each way";
  } else if (!finite(history_s) || history_s < 0.0 || history_s > 60.0) {
    e << "history_s = " << history_s << ": must be in [0, 60] seconds";
  } else if (devkit_parity) {
    const int side = canvas_side_px(*this);
    const auto [c0, c1] = crop_cols(*this, side);
    if (side > 8192) {
      e << "devkit_parity: the devkit's canvas of " << side << " pixels is too large (at most 8192)";
    } else if (c1 - c0 != cols() || rows() > side || c0 < 0 || c1 > side) {
      e << "devkit_parity: the devkit's crop (columns " << c0 << ".." << c1 << " of " << side
        << ") is not a " << rows() << " x " << cols() << " raster for these extents; use the fast path";
    }
  }
  return e.str();
}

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

constexpr double kLaneDiscretizationM = 1.0;  // draw_lanes_in_agent_frame's discretization
constexpr double kLaneRadiusM = 50.0;         // its query radius
constexpr int kLaneThicknessPx = 5;           // its cv2.line thickness
constexpr ns::MapLayer kPolygonLayers[3] = {ns::MapLayer::kDrivableArea, ns::MapLayer::kPedCrossing,
                                            ns::MapLayer::kWalkway};
constexpr std::array<std::uint8_t, 3> kLayerColors[3] = {{255, 255, 255}, {119, 136, 153}, {0, 0, 255}};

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
};

Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// The fast path's map labels: 0 none, 1..3 drivable / ped_crossing / walkway, then lane
// colours by hue bin.
constexpr int kFirstLaneLabel = 4;
constexpr int kLaneHueBins = 256 - kFirstLaneLabel;

const std::array<std::array<std::uint8_t, 3>, 256>& label_palette() {
  static const auto palette = [] {
    std::array<std::array<std::uint8_t, 3>, 256> p{};
    for (int i = 0; i < 3; ++i) p[i + 1] = kLayerColors[i];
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

// combinators.add_foreground_to_image in place: where the foreground's grey value
// (cv2.COLOR_BGR2GRAY of the RGB array, as the devkit calls it) is > 0 it replaces the
// base.
void add_foreground(cv::Mat& base, const cv::Mat& fg, cv::Mat& gray) {
  cv::cvtColor(fg, gray, cv::COLOR_BGR2GRAY);
  fg.copyTo(base, gray);  // copyTo's mask: non-zero grey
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

  void render_parity(const RasterParams& p, ns::RecordIndex target, cv::Mat& out) const;
  void render_fast(const RasterParams& p, ns::RecordIndex target, cv::Mat& out) const;
};

// ---------------------------------------------------------------------------------------
// Devkit-parity path: StaticLayerRasterizer + AgentBoxesWithFadedHistory + Rasterizer,
// step by step on the devkit's side x side canvas.
void Rasterizer::Impl::render_parity(const RasterParams& p, ns::RecordIndex target, cv::Mat& out) const {
  Scratch& s = scratch();
  const auto& ann = tables.sample_annotation[target];
  const double x = ann.translation[0], y = ann.translation[1];
  const double yaw = annotation_yaw(ann);
  const double side_m = canvas_side_m(p);
  const int side = canvas_side_px(p);
  const auto [c0, c1] = crop_cols(p, side);
  const int rows = p.rows();
  const auto data = map_data(tables.map_name_of_sample(ann.sample));
  const ns::MapExpansion& map = data->map;

  // --- map layers: get_map_mask(patch (x, y, side_m, side_m), angle) --------------------
  const double patch_angle_deg = angle_of_rotation(correct_yaw(yaw)) * 180 / std::numbers::pi;
  // shapely.affinity.rotate(geom, -patch_angle, origin=(x, y)): its matrix, as it builds it.
  const double rot_rad = -patch_angle_deg * std::numbers::pi / 180.0;
  double cosp = std::cos(rot_rad), sinp = std::sin(rot_rad);
  if (std::abs(cosp) < 2.5e-16) cosp = 0.0;
  if (std::abs(sinp) < 2.5e-16) sinp = 0.0;
  const double xoff = x - x * cosp + y * sinp;
  const double yoff = y - x * sinp - y * cosp;
  const double half = side_m / 2.0;
  const double scale = side / side_m;  // canvas_h / patch_h
  // The patch rotated into the global frame: its bounding box for the index query.
  const double reach = half * (std::abs(cosp) + std::abs(sinp)) + 1.0;
  const ns::Box patch_box{x - reach, y - reach, x + reach, y + reach};
  auto to_local = [&](const std::vector<Vec2>& ring, std::vector<Vec2>& tmp) {
    tmp.clear();
    for (const Vec2& q : ring) {
      const double rx = cosp * q.x + (-sinp) * q.y + xoff;  // a*x + b*y + xoff
      const double ry = sinp * q.x + cosp * q.y + yoff;
      tmp.push_back({1.0 * rx + 0.0 * ry + (-x), 0.0 * rx + 1.0 * ry + (-y)});
    }
  };
  auto to_pixels = [&](const std::vector<Vec2>& clipped, std::vector<cv::Point>& pts) {
    pts.clear();
    for (const Vec2& q : clipped) {
      const double tx = 1.0 * q.x + 0.0 * q.y + half;  // affine_transform(trans_x, trans_y)
      const double ty = 0.0 * q.x + 1.0 * q.y + half;
      pts.emplace_back(round_half_even(scale * tx + 0.0 * ty + 0.0), round_half_even(0.0 * tx + scale * ty + 0.0));
    }
  };
  std::vector<Vec2> local, clipped;
  s.mask.create(side, side, CV_8U);
  for (int li = 0; li < 3; ++li) {
    s.mask.setTo(0);
    const ns::MapLayer layer = kPolygonLayers[li];
    for (std::uint32_t e : map.records_in_box(layer, patch_box, ns::QueryMode::kBoundsOverlap)) {
      for (std::uint32_t pi : map.elements(layer)[e].polygons) {
        const ns::MapPolygon& poly = map.polygons()[pi];
        to_local(poly.exterior, local);
        detail::clip_ring_to_box(local, -half, -half, half, half, clipped);
        if (clipped.size() < 3) continue;
        s.rings.resize(1);
        to_pixels(clipped, s.rings[0]);
        // A hole that crosses the patch's edge becomes part of shapely's clipped exterior
        // (its edge pixels are then filled, not cleared): draw it in the exterior's
        // fillPoly call, whose even-odd spans are those of the merged ring. Holes wholly
        // inside stay interiors, cleared afterwards as the devkit does.
        s.holes.clear();
        for (const auto& hole : poly.holes) {
          to_local(hole, local);
          const bool inside = std::all_of(local.begin(), local.end(), [&](const Vec2& q) {
            return q.x >= -half && q.x <= half && q.y >= -half && q.y <= half;
          });
          detail::clip_ring_to_box(local, -half, -half, half, half, clipped);
          if (clipped.size() < 3) continue;
          auto& dst = inside ? s.holes : s.rings;
          dst.emplace_back();
          to_pixels(clipped, dst.back());
        }
        cv::fillPoly(s.mask, s.rings, cv::Scalar(1));
        if (!s.holes.empty()) cv::fillPoly(s.mask, s.holes, cv::Scalar(0));
      }
    }
    // mask[::-1, :] (the map's y axis points up), cropped, coloured.
    cv::Mat& layer_img = s.layer_u8[li];
    layer_img.create(rows, c1 - c0, CV_8UC3);
    const auto& color = kLayerColors[li];
    for (int r = 0; r < rows; ++r) {
      const std::uint8_t* m = s.mask.ptr<std::uint8_t>(side - 1 - r) + c0;
      std::uint8_t* o = layer_img.ptr<std::uint8_t>(r);
      for (int c = 0; c < c1 - c0; ++c) {
        const bool on = m[c] != 0;
        o[3 * c + 0] = on ? color[0] : 0;
        o[3 * c + 1] = on ? color[1] : 0;
        o[3 * c + 2] = on ? color[2] : 0;
      }
    }
  }

  // The rotation both float64 layers get: about the canvas centre, onto +y.
  const cv::Mat rotation =
      cv::getRotationMatrix2D(cv::Point2f(static_cast<float>(side / 2.0), static_cast<float>(side / 2.0)),
                              angle_of_rotation(yaw) * 180 / std::numbers::pi, 1);
  // warpAffine then the crop and astype('uint8'), computed for the crop's pixels only.
  const cv::Rect source = detail::warp_source_rect(rotation, c0, c1, rows, side);
  auto warp_crop = [&](cv::Mat& dst_u8) { detail::warp_crop_u8(s.canvas, rotation, c0, c1, rows, dst_u8); };
  // Draws only what can reach the pixels the crop reads (skipping the rest is exact:
  // a primitive changes no pixel outside its bounding box), and records where it drew.
  auto draw_if_seen = [&](cv::Rect bounds, int pad, auto&& draw) {
    bounds = cv::Rect(bounds.x - pad, bounds.y - pad, bounds.width + 2 * pad, bounds.height + 2 * pad);
    if ((bounds & source).empty()) return;
    draw();
    s.canvas.mark(bounds);
  };

  // --- lanes: draw_lanes_in_agent_frame ---------------------------------------------------
  s.canvas.reset(side);
  {
    const int centre = py_int(side / 2.0);
    const ns::Box box{x - kLaneRadiusM, y - kLaneRadiusM, x + kLaneRadiusM, y + kLaneRadiusM};
    auto pixel = [&](const geometry::Pose2& q) {
      const double col = (q.position.x - x) / p.resolution_m;
      const double row = -(q.position.y - y) / p.resolution_m;
      return cv::Point(py_int(centre + col), py_int(centre + row));
    };
    for (auto [layer, lines] : {std::pair{ns::MapLayer::kLane, &data->lanes},
                                std::pair{ns::MapLayer::kLaneConnector, &data->connectors}}) {
      for (std::uint32_t e : map.records_in_box(layer, box, ns::QueryMode::kIntersects)) {
        const auto& poses = (*lines)[e].poses;
        for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
          const cv::Point a = pixel(poses[i]), b = pixel(poses[i + 1]);
          const cv::Rect bounds(cv::Point(std::min(a.x, b.x), std::min(a.y, b.y)),
                                cv::Point(std::max(a.x, b.x) + 1, std::max(a.y, b.y) + 1));
          draw_if_seen(bounds, kLaneThicknessPx, [&] {
            cv::line(s.canvas.ids(), a, b, cv::Scalar(s.canvas.add_color(color_by_yaw(yaw, poses[i].yaw_rad))),
                     kLaneThicknessPx);
          });
        }
      }
    }
  }
  warp_crop(s.layer_u8[3]);

  // Rasterizer.combine(drivable, ped_crossing, walkway, lanes) over black.
  out.setTo(cv::Scalar::all(0));
  for (int li = 0; li < 4; ++li) add_foreground(out, s.layer_u8[li], s.gray);

  // --- agents: AgentBoxesWithFadedHistory ---------------------------------------------------
  s.canvas.reset(side);
  {
    const double centre = side / 2.0;
    for (const AgentTrack& t : tracks(target, p.history_s)) {
      const int n = static_cast<int>(t.annotations.size());
      for (int i = 0; i < n; ++i) {
        const auto& a = tables.sample_annotation[t.annotations[i]];
        const double a_yaw = annotation_yaw(a);
        const int row = py_int(centre + (-(a.translation[1] - y) / p.resolution_m));
        const int col = py_int(centre + (a.translation[0] - x) / p.resolution_m);
        const double width = a.size_m[0] / p.resolution_m, length = a.size_m[1] / p.resolution_m;
        const cv::RotatedRect rect(cv::Point2f(static_cast<float>(col), static_cast<float>(row)),
                                   cv::Size2f(static_cast<float>(length), static_cast<float>(width)),
                                   static_cast<float>(-a_yaw * 180 / std::numbers::pi));
        cv::Point2f corners[4];
        rect.points(corners);
        std::vector<std::vector<cv::Point>> box(1);
        for (const auto& c : corners) box[0].emplace_back(static_cast<int>(c.x), static_cast<int>(c.y));
        Rgb color = track_color(t, t.annotations[i]);
        if (n > 1) color = fade_color(color, i, n - 1, p.fade);
        draw_if_seen(cv::boundingRect(box[0]), 2, [&] {
          cv::fillPoly(s.canvas.ids(), box, cv::Scalar(s.canvas.add_color(color)));
        });
      }
    }
  }
  warp_crop(s.agents_u8);
  // InputRepresentation: Rasterizer.combine([static, agents]); the static image is already
  // over black, so only the agents' overlay remains.
  add_foreground(out, s.agents_u8, s.gray);
}

// ---------------------------------------------------------------------------------------
// Fast path: everything drawn straight into the agent frame at the output's size, 8-bit,
// only what is in view. Pixel-centre coordinates: the agent at (row, col) =
// (ahead / res, left / res); agent-frame (x right, y forward) lands at
// col = (left + x) / res, row = (ahead - y) / res.
void Rasterizer::Impl::render_fast(const RasterParams& p, ns::RecordIndex target, cv::Mat& out) const {
  Scratch& s = scratch();
  const auto& ann = tables.sample_annotation[target];
  const double x0 = ann.translation[0], y0 = ann.translation[1];
  const double yaw = annotation_yaw(ann);
  const double fx = std::cos(yaw), fy = std::sin(yaw);  // forward
  const double inv_res = 1.0 / p.resolution_m;
  const double col0 = p.meters_left * inv_res, row0 = p.meters_ahead * inv_res;
  const int rows = out.rows, cols = out.cols;
  constexpr int kShift = 4;  // sub-pixel bits of the OpenCV primitives
  constexpr double kOne = 1 << kShift;
  auto to_px = [&](double gx, double gy) {
    const double dx = gx - x0, dy = gy - y0;
    const double ax = dx * fy - dy * fx;  // right
    const double ay = dx * fx + dy * fy;  // forward
    return Vec2{col0 + ax * inv_res, row0 - ay * inv_res};
  };
  auto fixed = [&](const Vec2& q) {
    return cv::Point(static_cast<int>(std::lround(q.x * kOne)), static_cast<int>(std::lround(q.y * kOne)));
  };
  // The view in the global frame (its bounding box) with a margin for line widths.
  ns::Box view{1e300, 1e300, -1e300, -1e300};
  for (double ax : {-p.meters_left, p.meters_right}) {
    for (double ay : {-p.meters_behind, p.meters_ahead}) {
      const double gx = x0 + ax * fy + ay * fx, gy = y0 - ax * fx + ay * fy;
      view.x_min = std::min(view.x_min, gx), view.x_max = std::max(view.x_max, gx);
      view.y_min = std::min(view.y_min, gy), view.y_max = std::max(view.y_max, gy);
    }
  }
  const double margin_m = 1.0 + 4 * p.resolution_m;
  view = {view.x_min - margin_m, view.y_min - margin_m, view.x_max + margin_m, view.y_max + margin_m};
  const double lo_x = -4.0, lo_y = -4.0, hi_x = cols + 3.0, hi_y = rows + 3.0;  // clip rectangle, px

  const auto data = map_data(tables.map_name_of_sample(ann.sample));
  const ns::MapExpansion& map = data->map;

  // The map as one 8-bit label image (single-channel OpenCV fills are memsets): 0 none,
  // 1..3 the polygon layers, kFirstLaneLabel.. lane colours by hue bin. Each layer
  // overwrites the ones before it, as Rasterizer.combine's foreground does (no layer
  // colour is black). A layer with holes is filled as its own mask first (exteriors,
  // then holes cleared, as the devkit's mask), so that its holes show the layers below.
  cv::Mat& labels = s.labels;
  labels.create(rows, cols, CV_8U);
  labels.setTo(0);
  std::vector<Vec2> px, clipped;
  auto ring_to_fixed = [&](const std::vector<Vec2>& ring, std::vector<cv::Point>& pts) {
    px.clear();
    for (const Vec2& q : ring) px.push_back(to_px(q.x, q.y));
    detail::clip_ring_to_box(px, lo_x, lo_y, hi_x, hi_y, clipped);
    pts.clear();
    for (const Vec2& q : clipped) pts.push_back(fixed(q));
    return pts.size() >= 3;
  };
  for (int li = 0; li < 3; ++li) {
    const ns::MapLayer layer = kPolygonLayers[li];
    const auto records = map.records_in_box(layer, view, ns::QueryMode::kBoundsOverlap);
    bool any_holes = false;
    for (std::uint32_t e : records) {
      for (std::uint32_t pi : map.elements(layer)[e].polygons) {
        const auto& poly = map.polygons()[pi];
        any_holes |= !poly.holes.empty() && poly.bounds.overlaps(view);
      }
    }
    cv::Mat* target_img = &labels;
    if (any_holes) {
      s.mask.create(rows, cols, CV_8U);
      s.mask.setTo(0);
      target_img = &s.mask;
    }
    const cv::Scalar on(li + 1);
    for (std::uint32_t e : records) {
      for (std::uint32_t pi : map.elements(layer)[e].polygons) {
        const ns::MapPolygon& poly = map.polygons()[pi];
        if (!poly.bounds.overlaps(view)) continue;
        s.rings.resize(1);
        if (!ring_to_fixed(poly.exterior, s.rings[0])) continue;
        cv::fillPoly(*target_img, s.rings, on, cv::LINE_8, kShift);
        for (const auto& hole : poly.holes) {
          if (ring_to_fixed(hole, s.rings[0])) cv::fillPoly(*target_img, s.rings, cv::Scalar(0), cv::LINE_8, kShift);
        }
      }
    }
    if (any_holes) labels.setTo(on, s.mask);
  }

  // Lanes and lane connectors: 5 px centerlines coloured by heading relative to the agent
  // (the hue of color_by_yaw, binned to kLaneHueBins levels: at most ~3 levels of 255 off).
  {
    auto outside = [&](const Vec2& a, const Vec2& b) {
      return (a.x < lo_x && b.x < lo_x) || (a.x > hi_x && b.x > hi_x) || (a.y < lo_y && b.y < lo_y) ||
             (a.y > hi_y && b.y > hi_y);
    };
    for (auto [layer, lines] : {std::pair{ns::MapLayer::kLane, &data->lanes},
                                std::pair{ns::MapLayer::kLaneConnector, &data->connectors}}) {
      for (std::uint32_t e : map.records_in_box(layer, view, ns::QueryMode::kBoundsOverlap)) {
        const auto& poses = (*lines)[e].poses;
        if (poses.size() < 2) continue;
        Vec2 a = to_px(poses[0].position.x, poses[0].position.y);
        for (std::size_t i = 0; i + 1 < poses.size(); ++i) {
          const Vec2 b = to_px(poses[i + 1].position.x, poses[i + 1].position.y);
          if (!outside(a, b)) {
            cv::line(labels, fixed(a), fixed(b), cv::Scalar(lane_label(yaw, poses[i].yaw_rad)), kLaneThicknessPx,
                     cv::LINE_8, kShift);
          }
          a = b;
        }
      }
    }
  }
  // Labels to colours: one 4-byte store per pixel (its 4th byte is overwritten by the
  // next pixel; the last pixel of a row is stored byte by byte).
  const auto& palette = label_palette();
  std::array<std::uint32_t, 256> packed;
  for (int i = 0; i < 256; ++i) {
    std::memcpy(&packed[i], palette[i].data(), 3);
    reinterpret_cast<std::uint8_t*>(&packed[i])[3] = 0;
  }
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* l = labels.ptr<std::uint8_t>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    for (int c = 0; c + 1 < cols; ++c) std::memcpy(o + 3 * c, &packed[l[c]], 4);
    const auto& last = palette[l[cols - 1]];
    std::memcpy(o + 3 * (cols - 1), last.data(), 3);
  }

  // Agents: boxes from size and yaw, history oldest first, present last, on top of the map.
  {
    const double view_radius_m = std::hypot(std::max(p.meters_left, p.meters_right),
                                            std::max(p.meters_ahead, p.meters_behind));
    cv::Point corners[4];
    for (const AgentTrack& t : tracks(target, p.history_s)) {
      const int n = static_cast<int>(t.annotations.size());
      for (int i = 0; i < n; ++i) {
        const auto& a = tables.sample_annotation[t.annotations[i]];
        const double half_w = a.size_m[0] / 2, half_l = a.size_m[1] / 2;
        const double cx = a.translation[0], cy = a.translation[1];
        if (std::hypot(cx - x0, cy - y0) > view_radius_m + half_w + half_l + 1.0) continue;
        Rgb color = track_color(t, t.annotations[i]);
        if (n > 1) color = fade_color(color, i, n - 1, p.fade);
        const double a_yaw = annotation_yaw(a);
        const double ux = std::cos(a_yaw), uy = std::sin(a_yaw);  // along the length
        const double vx = -uy, vy = ux;                            // along the width
        const double sl[4] = {1, 1, -1, -1}, sw[4] = {1, -1, -1, 1};
        for (int k = 0; k < 4; ++k) {
          corners[k] = fixed(to_px(cx + sl[k] * half_l * ux + sw[k] * half_w * vx,
                                   cy + sl[k] * half_l * uy + sw[k] * half_w * vy));
        }
        cv::fillConvexPoly(out, corners, 4, scalar_u8(color), cv::LINE_8, kShift);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------

Rasterizer::Rasterizer(const ns::Tables& tables, RasterParams params)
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
  const std::size_t need = static_cast<std::size_t>(params_.rows()) * static_cast<std::size_t>(params_.cols()) * 3;
  if (rgb.size() != need) {
    throw std::invalid_argument("Rasterizer::render_into: buffer of " + std::to_string(rgb.size()) +
                                " bytes, need rows * cols * 3 = " + std::to_string(need));
  }
  const ns::RecordIndex target = impl_->helper.annotation(agent_token);  // InputError when unknown
  cv::Mat out(params_.rows(), params_.cols(), CV_8UC3, rgb.data());
  if (params_.devkit_parity) {
    impl_->render_parity(params_, target, out);
  } else {
    impl_->render_fast(params_, target, out);
  }
}

}  // namespace covernet::raster
