#include "covernet/synth/detail/drivable_mask.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace covernet::synth {

namespace {

constexpr std::uint8_t kOn = 255;

// Where the row through `y` crosses the polygon's edges, sorted, by point_in_polygon's own
// rule and arithmetic (the same a, b roles), so that both decide a pixel centre alike.
void crossings(const Polygon& polygon, double y, std::vector<double>& xs) {
  xs.clear();
  for (std::size_t i = 0, n = polygon.size(), j = n - 1; i < n; j = i++) {
    const geometry::Vec2 a = polygon[i], b = polygon[j];
    if ((a.y > y) != (b.y > y)) xs.push_back((b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x);
  }
  std::sort(xs.begin(), xs.end());
}

// The first column whose centre x = (col + 0.5) * res satisfies `inside`, searching up
// from a guess made by division (which may be one off either way).
template <class Pred>
int first_column(double x, double res, int cols, Pred inside) {
  int c = std::clamp(static_cast<int>(std::floor(x / res - 0.5)), 0, cols);
  while (c > 0 && inside((c - 1 + 0.5) * res)) --c;
  while (c < cols && !inside((c + 0.5) * res)) ++c;
  return c;
}

}  // namespace

raster::GrayImage drivable_mask(const RoadMap& map, double res) {
  if (!(res > 0.0) || !std::isfinite(res)) {
    throw std::invalid_argument("drivable_mask: resolution " + std::to_string(res) + " m/px must be > 0");
  }
  raster::GrayImage mask;
  mask.cols = static_cast<int>(std::ceil(map.width_m / res));
  mask.rows = static_cast<int>(std::ceil(map.height_m / res));
  mask.gray.assign(static_cast<std::size_t>(mask.rows) * static_cast<std::size_t>(mask.cols), 0);
  std::vector<double> xs;
  for (const Polygon& polygon : map.drivable) {
    if (polygon.size() < 3) continue;
    double y_lo = polygon.front().y, y_hi = y_lo;
    for (const geometry::Vec2& p : polygon) y_lo = std::min(y_lo, p.y), y_hi = std::max(y_hi, p.y);
    // Rows whose centre y = (rows - row - 0.5) * res can lie in [y_lo, y_hi], one spare each side.
    const int row_first = std::max(0, static_cast<int>(std::floor(mask.rows - y_hi / res - 0.5)) - 1);
    const int row_last = std::min(mask.rows - 1, static_cast<int>(std::ceil(mask.rows - y_lo / res - 0.5)) + 1);
    for (int row = row_first; row <= row_last; ++row) {
      const double y = (mask.rows - row - 0.5) * res;
      crossings(polygon, y, xs);
      std::uint8_t* line = mask.gray.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(mask.cols);
      // A centre x is inside when an odd number of crossings lie strictly right of it
      // (point_in_polygon's p.x < crossing): between crossings 2m and 2m + 1, that is
      // x >= xs[2m] and x < xs[2m + 1] for an even count.
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        const double x0 = xs[k], x1 = xs[k + 1];
        const int c0 = first_column(x0, res, mask.cols, [&](double x) { return x >= x0; });
        const int c1 = first_column(x1, res, mask.cols, [&](double x) { return x >= x1; });
        if (c1 > c0) std::fill(line + c0, line + c1, kOn);
      }
    }
  }
  return mask;
}

void write_drivable_mask_png(const RoadMap& map, const std::filesystem::path& path, double res) {
  raster::write_png(path, drivable_mask(map, res));
}

}  // namespace covernet::synth
