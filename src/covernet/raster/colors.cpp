#include "covernet/raster/colors.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "covernet/data/nuscenes/predict_helper.hpp"

namespace covernet::raster {

double python_mod(double a, double b) {
  double m = std::fmod(a, b);
  if (m != 0.0) {
    if ((b < 0.0) != (m < 0.0)) m += b;
  } else {
    m = std::copysign(0.0, b);
  }
  return m;
}

Hsv rgb_to_hsv(const Rgb& c) {
  const double r = c[0], g = c[1], b = c[2];
  const double maxc = std::max({r, g, b});
  const double minc = std::min({r, g, b});
  const double rangec = maxc - minc;
  const double v = maxc;
  if (minc == maxc) return {0.0, 0.0, v};
  const double s = rangec / maxc;
  const double rc = (maxc - r) / rangec;
  const double gc = (maxc - g) / rangec;
  const double bc = (maxc - b) / rangec;
  double h;
  if (r == maxc) {
    h = bc - gc;
  } else if (g == maxc) {
    h = 2.0 + rc - bc;
  } else {
    h = 4.0 + gc - rc;
  }
  h = python_mod(h / 6.0, 1.0);
  return {h, s, v};
}

Rgb hsv_to_rgb(const Hsv& hsv) {
  const double h = hsv[0], s = hsv[1], v = hsv[2];
  if (s == 0.0) return {v, v, v};
  long i = static_cast<long>(h * 6.0);  // int() truncates
  const double f = (h * 6.0) - static_cast<double>(i);
  const double p = v * (1.0 - s);
  const double q = v * (1.0 - s * f);
  const double t = v * (1.0 - s * (1.0 - f));
  i = ((i % 6) + 6) % 6;  // Python's non-negative modulo
  switch (i) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

Rgb fade_color(const Rgb& color, int step, int total_steps, FadeMode mode) {
  if (step == total_steps) return color;
  const Hsv hsv = rgb_to_hsv(color);
  if (mode == FadeMode::kValue) {
    // agents.py: increment = (v / 255 - LOWEST_VALUE) / total; value = LOWEST + step * increment.
    const double increment = (hsv[2] / 255. - kLowestFade) / total_steps;
    const double new_value = kLowestFade + step * increment;
    return hsv_to_rgb({hsv[0], hsv[1], new_value * 255.});
  }
  // The paper's saturation fade: the same linear ramp on saturation, relative to the
  // colour's own saturation, value unchanged.
  const double increment = (1.0 - kLowestFade) / total_steps;
  const double new_saturation = hsv[1] * (kLowestFade + step * increment);
  return hsv_to_rgb({hsv[0], new_saturation, hsv[2]});
}

std::optional<Rgb> default_agent_color(std::string_view name) {
  if (name.find("vehicle") != std::string_view::npos) return kVehicleColor;
  if (name.find("object") != std::string_view::npos) return kObjectColor;
  if (name.find("human") != std::string_view::npos || name.find("animal") != std::string_view::npos) {
    return kHumanColor;
  }
  return std::nullopt;
}

Rgb color_by_yaw(double agent_yaw_rad, double lane_yaw_rad) {
  constexpr double kPi = std::numbers::pi;
  double angle = data::nuscenes::devkit_angle_diff(agent_yaw_rad, lane_yaw_rad, 2 * kPi) + kPi;
  angle = angle * 180 / kPi;
  const Rgb n = hsv_to_rgb({angle / 360, 1., 1.});
  return {n[0] * 255, n[1] * 255, n[2] * 255};
}

double angle_of_rotation(double yaw_rad) {
  const double minus = -yaw_rad;
  const double sign = minus > 0.0 ? 1.0 : minus < 0.0 ? -1.0 : 0.0;  // np.sign
  return (std::numbers::pi / 2) + sign * std::abs(yaw_rad);
}

double correct_yaw(double yaw_rad) {
  return yaw_rad <= 0 ? -std::numbers::pi - yaw_rad : std::numbers::pi - yaw_rad;
}

}  // namespace covernet::raster
