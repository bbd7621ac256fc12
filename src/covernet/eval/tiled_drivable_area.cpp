#include "covernet/eval/tiled_drivable_area.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::eval {

namespace {

// numpy's round (half to even) of a finite double, as an integer.
std::int64_t numpy_round(double v) { return static_cast<std::int64_t>(std::nearbyint(v)); }

}  // namespace

TiledDrivableArea::TiledDrivableArea(std::vector<DrivablePolygon> polygons, MapExtent extent, TileCacheOptions cache)
    : rows_(numpy_round(extent.height_m * 10.0)),
      cols_(numpy_round(extent.width_m * 10.0)),
      cache_options_(cache) {
  if (!(extent.width_m > 0.0) || !(extent.height_m > 0.0) || rows_ <= 0 || cols_ <= 0 || rows_ > INT32_MAX ||
      cols_ > INT32_MAX) {
    throw InputError("drivable area: extent " + std::to_string(extent.width_m) + " x " +
                     std::to_string(extent.height_m) + " m is empty or too large for a 10 px/m mask");
  }
  if (cache_options_.tile_px <= 0 || cache_options_.max_tiles == 0) {
    throw InputError("drivable area: tile cache of " + std::to_string(cache_options_.max_tiles) + " tiles of " +
                     std::to_string(cache_options_.tile_px) + " px: both must be positive");
  }
  // map_api.py: _get_layer_polygon moves by (-W/2, -H/2), _polygon_geom_to_mask by
  // (W/2, H/2) and scales by (canvas_w / W, canvas_h / H); shapely's affine_transform is
  // a * x + b * y + off in double, so x' = s_x ((x - W/2) + W/2), rounded half to even.
  const double half_w = extent.width_m / 2.0, half_h = extent.height_m / 2.0;
  const double scale_w = double(cols_) / extent.width_m, scale_h = double(rows_) / extent.height_m;
  auto lattice = [&](const std::vector<geometry::Vec2>& ring, std::size_t index) {
    if (ring.size() < 3) {
      throw InputError("drivable area polygon " + std::to_string(index) + " has a ring of " +
                       std::to_string(ring.size()) + " vertices (need 3)");
    }
    std::vector<LatticePoint> out;
    out.reserve(ring.size() + 1);
    for (const auto& v : ring) {
      const double c = scale_w * ((v.x - half_w) + half_w), r = scale_h * ((v.y - half_h) + half_h);
      if (!std::isfinite(c) || !std::isfinite(r) || std::abs(c) > 1e9 || std::abs(r) > 1e9) {
        throw InputError("drivable area polygon " + std::to_string(index) + " has a non-finite or huge vertex");
      }
      out.push_back({static_cast<std::int32_t>(numpy_round(c)), static_cast<std::int32_t>(numpy_round(r))});
    }
    out.push_back(out.front());  // shapely's ring coords repeat the first point
    return out;
  };
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    Polygon p;
    p.exterior = lattice(polygons[i].exterior, i);
    for (const auto& h : polygons[i].holes) p.holes.push_back(lattice(h, i));
    p.min_c = p.max_c = p.exterior[0].x;
    p.min_r = p.max_r = p.exterior[0].y;
    auto extend = [&](const std::vector<LatticePoint>& ring) {
      for (const auto& q : ring) {
        p.min_c = std::min<std::int64_t>(p.min_c, q.x), p.max_c = std::max<std::int64_t>(p.max_c, q.x);
        p.min_r = std::min<std::int64_t>(p.min_r, q.y), p.max_r = std::max<std::int64_t>(p.max_r, q.y);
      }
    };
    extend(p.exterior);
    for (const auto& h : p.holes) extend(h);
    polygons_.push_back(std::move(p));
  }
}

std::vector<std::uint8_t> TiledDrivableArea::render(const PixelWindow& w) const {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(std::max<std::int64_t>(w.rows, 0) *
                                                          std::max<std::int64_t>(w.cols, 0)),
                                0);
  if (out.empty()) return out;
  const auto rows = static_cast<std::int32_t>(rows_), cols = static_cast<std::int32_t>(cols_);
  for (const Polygon& p : polygons_) {
      // Every pixel a polygon's call sets lies in its rings' box (lines and spans stay
    // between the vertices; clipping only shrinks them). fill_poly_window clips to the
    // canvas, so pixels of the window outside it stay 0, as outside the devkit's mask.
    if (p.max_r < w.row0 || p.min_r >= w.row0 + w.rows || p.max_c < w.col0 || p.min_c >= w.col0 + w.cols) continue;
    fill_poly_window(std::span(&p.exterior, 1), rows, cols, w, 1, out.data());
    if (!p.holes.empty()) fill_poly_window(p.holes, rows, cols, w, 0, out.data());
  }
  return out;
}

const std::vector<std::uint8_t>& TiledDrivableArea::tile(std::int64_t tile_row, std::int64_t tile_col) const {
  const std::int64_t tiles_across = (cols_ + cache_options_.tile_px - 1) / cache_options_.tile_px;
  const std::int64_t key = tile_row * tiles_across + tile_col;
  if (auto it = tiles_.find(key); it != tiles_.end()) {
    lru_.splice(lru_.end(), lru_, it->second);  // now the most recently used
    return it->second->second;
  }
  if (lru_.size() >= cache_options_.max_tiles) {
    tiles_.erase(lru_.front().first);
    lru_.pop_front();
  }
  const std::int64_t t = cache_options_.tile_px;
  lru_.emplace_back(key, render({tile_row * t, tile_col * t, t, t}));
  ++rendered_;
  tiles_[key] = std::prev(lru_.end());
  return lru_.back().second;
}

bool TiledDrivableArea::contains(double x_m, double y_m) const {
  const MaskPixel px = devkit_mask_pixel(x_m, y_m, 10.0);
  if (px.row < 0 || px.col < 0 || px.row >= rows_ || px.col >= cols_) return false;
  const std::int64_t t = cache_options_.tile_px;
  const std::scoped_lock lock(mutex_);
  const auto& pixels = tile(px.row / t, px.col / t);
  return pixels[static_cast<std::size_t>((px.row % t) * t + px.col % t)] != 0;
}

std::size_t TiledDrivableArea::tiles_rendered() const {
  const std::scoped_lock lock(mutex_);
  return rendered_;
}

std::size_t TiledDrivableArea::tiles_cached() const {
  const std::scoped_lock lock(mutex_);
  return lru_.size();
}

std::unique_ptr<TiledDrivableArea> load_tiled_drivable_area(const std::filesystem::path& dataroot,
                                                            const std::string& map, std::string_view how_to_skip,
                                                            TileCacheOptions cache) {
  auto [polygons, extent] = devkit_drivable_polygons(dataroot, map, how_to_skip);
  return std::make_unique<TiledDrivableArea>(std::move(polygons), extent, cache);
}

}  // namespace covernet::eval
