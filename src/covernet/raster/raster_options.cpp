#include "covernet/raster/raster_options.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "covernet/raster/detail/devkit_canvas.hpp"

namespace covernet::raster {

using detail::py_int;

std::optional<FadeMode> parse_fade_mode(std::string_view text) {
  if (text == "value") return FadeMode::kValue;
  if (text == "saturation") return FadeMode::kSaturation;
  return std::nullopt;
}

std::string_view fade_mode_name(FadeMode mode) {
  return mode == FadeMode::kValue ? "value" : "saturation";
}

int RasterOptions::rows() const { return py_int((ahead_m + behind_m) / resolution_m_per_px); }
int RasterOptions::cols() const { return py_int((left_m + right_m) / resolution_m_per_px); }

namespace detail {

double canvas_side_m(const RasterOptions& p) { return 2 * std::max({p.ahead_m, p.behind_m, p.left_m, p.right_m}); }
int canvas_side_px(const RasterOptions& p) { return py_int(canvas_side_m(p) / p.resolution_m_per_px); }
std::pair<int, int> crop_cols(const RasterOptions& p, int side_px) {
  return {py_int(side_px / 2.0 - (p.left_m / p.resolution_m_per_px)),
          py_int(side_px / 2.0 + (p.right_m / p.resolution_m_per_px))};
}

}  // namespace detail

std::string RasterOptions::validate() const {
  std::ostringstream e;
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(resolution_m_per_px) || !(resolution_m_per_px > 0.0)) {
    e << "resolution_m = " << resolution_m_per_px << ": must be a positive number";
  } else if (!finite(ahead_m) || !finite(behind_m) || !finite(left_m) || !finite(right_m) ||
             ahead_m < 0 || behind_m < 0 || left_m < 0 || right_m < 0) {
    e << "meters_ahead/behind/left/right = " << ahead_m << "/" << behind_m << "/" << left_m << "/"
      << right_m << ": must be finite and >= 0";
  } else if (rows() < 1 || cols() < 1 || rows() > 8192 || cols() > 8192) {
    e << "raster of " << rows() << " x " << cols() << " pixels (extent / resolution_m): must be 1..8192 each way";
  } else if (!finite(history_s) || history_s < 0.0 || history_s > 60.0) {
    e << "history_s = " << history_s << ": must be in [0, 60] seconds";
  } else if (devkit_parity) {
    const int side = detail::canvas_side_px(*this);
    const auto [c0, c1] = detail::crop_cols(*this, side);
    if (side > 8192) {
      e << "devkit_parity: the devkit's canvas of " << side << " pixels is too large (at most 8192)";
    } else if (c1 - c0 != cols() || rows() > side || c0 < 0 || c1 > side) {
      e << "devkit_parity: the devkit's crop (columns " << c0 << ".." << c1 << " of " << side
        << ") is not a " << rows() << " x " << cols() << " raster for these extents; use the fast path";
    }
  }
  return e.str();
}

}  // namespace covernet::raster
