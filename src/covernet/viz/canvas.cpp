// The parts of viz that draw nothing themselves (colours, the world-to-pixel map, ticks):
// the same with or without cairo. The Canvas is in canvas_cairo.cpp or canvas_none.cpp.
#include "covernet/viz/canvas.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace covernet::viz {

Color palette(std::size_t i) {
  static constexpr Color kTab10[10] = {
      {0.122, 0.467, 0.706, 1}, {1.000, 0.498, 0.055, 1}, {0.173, 0.627, 0.173, 1},
      {0.839, 0.153, 0.157, 1}, {0.580, 0.404, 0.741, 1}, {0.549, 0.337, 0.294, 1},
      {0.890, 0.467, 0.761, 1}, {0.498, 0.498, 0.498, 1}, {0.737, 0.741, 0.133, 1},
      {0.090, 0.745, 0.812, 1}};
  return kTab10[i % 10];
}

Color ramp(double t) {
  // Viridis at five stops, linearly interpolated.
  static constexpr Color kStops[5] = {{0.267, 0.005, 0.329, 1}, {0.231, 0.322, 0.545, 1},
                                      {0.129, 0.569, 0.549, 1}, {0.369, 0.788, 0.384, 1},
                                      {0.993, 0.906, 0.144, 1}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  const Color& a = kStops[i];
  const Color& b = kStops[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b), 1.0};
}

WorldToPixel::WorldToPixel(double x_min, double x_max, double y_min, double y_max, double left_px,
                           double top_px, double right_px, double bottom_px, bool equal_aspect)
    : x_min_(x_min), x_max_(x_max), y_min_(y_min), y_max_(y_max), left_(left_px), bottom_(bottom_px) {
  if (!(x_max > x_min) || !(y_max > y_min) || !(right_px > left_px) || !(bottom_px > top_px)) {
    throw std::invalid_argument("WorldToPixel: empty world or pixel rectangle");
  }
  sx_ = (right_px - left_px) / (x_max - x_min);
  sy_ = (bottom_px - top_px) / (y_max - y_min);
  if (equal_aspect) {
    const double s = std::min(sx_, sy_);
    // Grow the world range on the axis with room to spare, keeping it centred.
    const double half_w = (right_px - left_px) / s / 2, half_h = (bottom_px - top_px) / s / 2;
    const double cx = (x_min + x_max) / 2, cy = (y_min + y_max) / 2;
    x_min_ = cx - half_w;
    x_max_ = cx + half_w;
    y_min_ = cy - half_h;
    y_max_ = cy + half_h;
    sx_ = sy_ = s;
  }
}

Point WorldToPixel::operator()(Point world) const {
  return {left_ + (world.x - x_min_) * sx_, bottom_ - (world.y - y_min_) * sy_};
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || target < 1) return {};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double t = first; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : std::round(t / step) * step);
  }
  return ticks;
}

std::string tick_label(double value) {
  char buf[32];
  if (value != 0.0 && (std::abs(value) >= 1e6 || std::abs(value) < 1e-3)) {
    std::snprintf(buf, sizeof buf, "%.3g", value);
  } else {
    std::snprintf(buf, sizeof buf, "%.4f", value);
    std::string s = buf;
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    if (s == "-0") s = "0";
    return s;
  }
  return buf;
}

}  // namespace covernet::viz
