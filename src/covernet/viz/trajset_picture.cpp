#include "covernet/core/error.hpp"
#include "covernet/viz/trajset_picture.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace covernet::viz {

std::string TrajectoryPictureOptions::validate() const {
  if (width_px < 100 || height_px < 100 || width_px > 8000 || height_px > 8000) {
    return "width_px x height_px = " + std::to_string(width_px) + " x " + std::to_string(height_px) +
           " must be within 100..8000";
  }
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) return "margin_m must be >= 0";
  return {};
}

Canvas draw_trajectory_sets(const std::vector<TrajectoryGroup>& groups,
                            const TrajectoryPictureOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) {
    throw InputError("TrajectoryPictureOptions." + p);
  }
  double x_lo = 0.0, x_hi = 0.0, y_lo = 0.0, y_hi = 0.0;  // the origin is always in view
  std::size_t total = 0;
  for (const TrajectoryGroup& g : groups) {
    if (g.set == nullptr) throw std::invalid_argument("draw_trajectory_sets: group '" + g.label + "' has no set");
    total += g.set->size();
    const auto& v = g.set->values();
    for (std::size_t i = 0; i + 1 < v.size(); i += 2) {
      if (!std::isfinite(v[i]) || !std::isfinite(v[i + 1])) continue;
      x_lo = std::min<double>(x_lo, v[i]);
      x_hi = std::max<double>(x_hi, v[i]);
      y_lo = std::min<double>(y_lo, v[i + 1]);
      y_hi = std::max<double>(y_hi, v[i + 1]);
    }
  }
  if (total == 0) throw std::invalid_argument("draw_trajectory_sets: no trajectories to draw");
  const double m = std::max(options.margin_m, 0.5);
  Canvas canvas(options.width_px, options.height_px);
  const double font = std::clamp(options.height_px / 45.0, 10.0, 20.0);
  const double left = 4.0 * font, right = options.width_px - 1.2 * font;
  const double top = options.title.empty() ? 1.2 * font : 2.8 * font;
  const double bottom = options.height_px - 3.4 * font;
  const WorldToPixel to_px(x_lo - m, x_hi + m, y_lo - m, y_hi + m, left, top, right, bottom, true);

  // Metre grid.
  const std::vector<double> x_ticks = nice_ticks(to_px.x_min(), to_px.x_max(), 6);
  const std::vector<double> y_ticks = nice_ticks(to_px.y_min(), to_px.y_max(), 8);
  for (double t : x_ticks) {
    const Point p = to_px(t, 0.0);
    canvas.line({p.x, top}, {p.x, bottom}, {t == 0.0 ? colors::kGrey : colors::kLightGrey, 1.0});
    canvas.text({p.x, bottom + 6}, tick_label(t), colors::kBlack, font * 0.85, Anchor::kCenter, Baseline::kTop);
  }
  for (double t : y_ticks) {
    const Point p = to_px(0.0, t);
    canvas.line({left, p.y}, {right, p.y}, {t == 0.0 ? colors::kGrey : colors::kLightGrey, 1.0});
    canvas.text({left - 6, p.y}, tick_label(t), colors::kBlack, font * 0.85, Anchor::kRight, Baseline::kMiddle);
  }
  canvas.rectangle_outline({left, top}, right - left, bottom - top, {colors::kBlack, 1.0});

  std::vector<LegendEntry> legend;
  for (const TrajectoryGroup& g : groups) {
    const trajset::TrajectorySet& set = *g.set;
    for (std::size_t k = 0; k < set.size(); ++k) {
      Color c = g.color.value_or(ramp(set.size() > 1 ? static_cast<double>(k) / (set.size() - 1) : 0.5));
      c.a = g.alpha;
      std::vector<Point> px{to_px(0.0, 0.0)};  // from the present
      const auto xy = set.trajectory(k);
      for (std::size_t t = 0; t < set.horizon(); ++t) px.push_back(to_px(xy[2 * t], xy[2 * t + 1]));
      canvas.polyline(px, {c, g.line_width_px});
      if (g.end_points) canvas.points({&px.back(), 1}, c, 1.8);
    }
    if (!g.label.empty()) legend.push_back({g.label, g.color.value_or(ramp(0.5)), false});
  }
  // The agent: a red triangle pointing +y (forward).
  const Point o = to_px(0.0, 0.0);
  const double s = std::max(4.0, 1.2 * to_px.px_per_unit_y());
  const Point tri[4] = {{o.x, o.y - s}, {o.x - 0.6 * s, o.y + 0.6 * s}, {o.x + 0.6 * s, o.y + 0.6 * s}, {o.x, o.y - s}};
  canvas.polyline(tri, {colors::kRed, 2.5});
  canvas.points({&o, 1}, colors::kRed, 3.0);

  canvas.text({(left + right) / 2, options.height_px - 0.6 * font}, "x (m, right)", colors::kBlack, font,
              Anchor::kCenter, Baseline::kBottom);
  canvas.text({1.1 * font, (top + bottom) / 2}, "y (m, forward)", colors::kBlack, font, Anchor::kCenter,
              Baseline::kMiddle, 90.0);
  if (!options.title.empty()) {
    canvas.text({(left + right) / 2, 0.9 * font}, options.title, colors::kBlack, font * 1.1, Anchor::kCenter,
                Baseline::kTop);
  }
  if (!legend.empty()) canvas.legend({left + 8, top + 8}, legend, font * 0.9);
  return canvas;
}

}  // namespace covernet::viz
