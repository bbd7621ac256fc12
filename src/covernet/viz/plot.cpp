#include "covernet/core/error.hpp"
#include "covernet/viz/plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace covernet::viz {

std::string LinePlotOptions::validate() const {
  if (width_px < 200 || height_px < 150 || width_px > 8000 || height_px > 8000) {
    return "width_px x height_px = " + std::to_string(width_px) + " x " + std::to_string(height_px) +
           " must be within 200..8000 x 150..8000";
  }
  if (legend_at != "upper right" && legend_at != "upper left" && legend_at != "lower left" &&
      legend_at != "lower right") {
    return "legend_at = '" + legend_at + "' is not upper/lower left/right";
  }
  return {};
}

Canvas draw_line_plot(const std::vector<LineSeries>& series, const LinePlotOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) {
    throw InputError("LinePlotOptions." + p);
  }
  auto y_value = [&](double y) { return options.log_y ? std::log10(y) : y; };
  auto usable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!options.log_y || y > 0.0);
  };
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  for (const LineSeries& s : series) {
    if (s.x.size() != s.y.size()) {
      throw std::invalid_argument("draw_line_plot: series '" + s.label + "' has " +
                                  std::to_string(s.x.size()) + " x and " + std::to_string(s.y.size()) + " y values");
    }
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!usable(s.x[i], s.y[i])) continue;
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, y_value(s.y[i]));
      y_hi = std::max(y_hi, y_value(s.y[i]));
    }
  }
  if (!(x_lo <= x_hi)) throw std::invalid_argument("draw_line_plot: no finite point to plot");
  if (options.y_from_zero && !options.log_y) {
    y_lo = std::min(y_lo, 0.0);
    y_hi = std::max(y_hi, 0.0);
  }
  if (x_hi == x_lo) { x_lo -= 0.5; x_hi += 0.5; }
  if (y_hi == y_lo) { y_lo -= 0.5; y_hi += 0.5; }
  // Ticks decide the final ranges, with a little headroom on y.
  const std::vector<double> x_ticks = nice_ticks(x_lo, x_hi, 8);
  std::vector<double> y_ticks = nice_ticks(y_lo, y_hi + 0.05 * (y_hi - y_lo), 6);
  if (options.log_y) {
    y_ticks.clear();
    for (double e = std::floor(y_lo); e <= std::ceil(y_hi); e += 1.0) y_ticks.push_back(e);
  }
  const double x_min = std::min(x_lo, x_ticks.front()), x_max = std::max(x_hi, x_ticks.back());
  const double y_min = std::min(y_lo, y_ticks.front());
  // Headroom above the highest point, so that markers are not cut by the frame.
  const double y_max = std::max(options.log_y ? y_hi + 0.05 : y_hi + 0.04 * (y_hi - y_lo), y_ticks.back());

  Canvas canvas(options.width_px, options.height_px);
  const double font = std::clamp(options.height_px / 36.0, 11.0, 22.0);
  const double left = 4.8 * font, right = options.width_px - 1.6 * font;
  const double top = options.title.empty() ? 1.6 * font : 3.0 * font;
  const double bottom = options.height_px - 3.6 * font;
  const WorldToPixel to_px(x_min, x_max, y_min, y_max, left, top, right, bottom, false);

  // Grid and ticks.
  for (double t : x_ticks) {
    const Point p = to_px(t, y_min);
    canvas.line({p.x, top}, {p.x, bottom}, {colors::kLightGrey, 1.0});
    canvas.line({p.x, bottom}, {p.x, bottom + 5}, {colors::kBlack, 1.0});
    canvas.text({p.x, bottom + 8}, tick_label(t), colors::kBlack, font * 0.85, Anchor::kCenter, Baseline::kTop);
  }
  for (double t : y_ticks) {
    const Point p = to_px(x_min, t);
    canvas.line({left, p.y}, {right, p.y}, {colors::kLightGrey, 1.0});
    canvas.line({left - 5, p.y}, {left, p.y}, {colors::kBlack, 1.0});
    const std::string label = options.log_y ? tick_label(std::pow(10.0, t)) : tick_label(t);
    canvas.text({left - 8, p.y}, label, colors::kBlack, font * 0.85, Anchor::kRight, Baseline::kMiddle);
  }
  canvas.rectangle_outline({left, top}, right - left, bottom - top, {colors::kBlack, 1.2});

  // Series.
  std::vector<LegendEntry> legend;
  for (std::size_t k = 0; k < series.size(); ++k) {
    const LineSeries& s = series[k];
    const Color color = s.color.value_or(palette(k));
    std::vector<Point> px;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (usable(s.x[i], s.y[i])) px.push_back(to_px(s.x[i], y_value(s.y[i])));
    }
    canvas.polyline(px, {color, 2.5, s.dashed});
    if (s.markers) canvas.points(px, color, 4.0);
    if (!s.label.empty()) legend.push_back({s.label, color, s.markers});
  }

  // Labels, title, legend.
  if (!options.x_label.empty()) {
    canvas.text({(left + right) / 2, options.height_px - 0.8 * font}, options.x_label, colors::kBlack, font,
                Anchor::kCenter, Baseline::kBottom);
  }
  if (!options.y_label.empty()) {
    canvas.text({1.2 * font, (top + bottom) / 2}, options.y_label, colors::kBlack, font, Anchor::kCenter,
                Baseline::kMiddle, 90.0);
  }
  if (!options.title.empty()) {
    canvas.text({(left + right) / 2, 1.0 * font}, options.title, colors::kBlack, font * 1.15,
                Anchor::kCenter, Baseline::kTop);
  }
  if (!legend.empty()) {
    double widest = 0.0;
    for (const LegendEntry& e : legend) widest = std::max(widest, canvas.text_width(e.label, font * 0.9));
    const double w = widest + 0.6 * font * 0.9 * 3 + 2.2 * font * 0.9;
    const double h = 0.6 * font * 0.9 * 1.5 + 1.5 * font * 0.9 * static_cast<double>(legend.size());
    const bool upper = options.legend_at.starts_with("upper");
    const bool on_right = options.legend_at.ends_with("right");
    const Point corner{on_right ? right - w - 10 : left + 10, upper ? top + 10 : bottom - h - 10};
    canvas.legend(corner, legend, font * 0.9);
  }
  return canvas;
}

}  // namespace covernet::viz
