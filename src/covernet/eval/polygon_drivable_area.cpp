#include "covernet/eval/polygon_drivable_area.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"

namespace covernet::eval {

namespace {

// numpy's round (half to even) of a finite double, as an integer.
std::int64_t numpy_round(double v) { return static_cast<std::int64_t>(std::nearbyint(v)); }

// Whether lattice point (c, r) lies inside the ring or on its boundary (exact integer
// arithmetic: vertices and point are integers).
bool inside_or_on(const std::vector<std::pair<std::int64_t, std::int64_t>>& ring, std::int64_t c, std::int64_t r) {
  bool inside = false;
  const std::size_t n = ring.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const auto [xi, yi] = ring[i];
    const auto [xj, yj] = ring[j];
    // On the segment j -> i?
    const std::int64_t cross = (xi - xj) * (r - yj) - (yi - yj) * (c - xj);
    if (cross == 0 && std::min(xi, xj) <= c && c <= std::max(xi, xj) && std::min(yi, yj) <= r &&
        r <= std::max(yi, yj)) {
      return true;
    }
    // Even-odd crossing of the ray to +x.
    if ((yi > r) != (yj > r)) {
      // x of the edge at height r, compared without division: c < xj + (r - yj)(xi - xj)/(yi - yj).
      const std::int64_t num = (r - yj) * (xi - xj), den = yi - yj;
      const bool left = den > 0 ? (c - xj) * den < num : (c - xj) * den > num;
      if (left) inside = !inside;
    }
  }
  return inside;
}

}  // namespace

std::optional<MapExtent> devkit_map_extent(std::string_view map_name) {
  // map_api.py MapExplorer.get_map_mask.
  if (map_name == "singapore-onenorth") return MapExtent{1585.6, 2025.0};
  if (map_name == "singapore-hollandvillage") return MapExtent{2808.3, 2922.9};
  if (map_name == "singapore-queenstown") return MapExtent{3228.6, 3687.1};
  if (map_name == "boston-seaport") return MapExtent{2979.5, 2118.1};
  return std::nullopt;
}

PolygonDrivableArea::PolygonDrivableArea(std::vector<DrivablePolygon> polygons, MapExtent extent,
                                         double pixels_per_meter)
    : rows_(numpy_round(extent.height_m * pixels_per_meter)),
      cols_(numpy_round(extent.width_m * pixels_per_meter)),
      pixels_per_meter_(pixels_per_meter) {
  if (!(pixels_per_meter > 0.0) || rows_ <= 0 || cols_ <= 0) {
    throw InputError("drivable area: extent " + std::to_string(extent.width_m) + " x " +
                     std::to_string(extent.height_m) + " m at " + std::to_string(pixels_per_meter) +
                     " px/m is empty");
  }
  auto rasterise = [&](const std::vector<geometry::Vec2>& ring, std::size_t index) {
    if (ring.size() < 3) {
      throw InputError("drivable area polygon " + std::to_string(index) + " has a ring of " +
                       std::to_string(ring.size()) + " vertices (need 3)");
    }
    Ring out;
    for (const auto& v : ring) {
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || std::abs(v.x) > 1e9 || std::abs(v.y) > 1e9) {
        throw InputError("drivable area polygon " + std::to_string(index) + " has a non-finite vertex");
      }
      out.emplace_back(numpy_round(v.x * pixels_per_meter), numpy_round(v.y * pixels_per_meter));
    }
    return out;
  };
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    Rasterised p;
    p.exterior = rasterise(polygons[i].exterior, i);
    for (const auto& h : polygons[i].holes) p.holes.push_back(rasterise(h, i));
    p.min_c = p.max_c = p.exterior[0].first;
    p.min_r = p.max_r = p.exterior[0].second;
    auto extend = [&](const Ring& ring) {
      for (const auto& [c, r] : ring) {
        p.min_c = std::min(p.min_c, c), p.max_c = std::max(p.max_c, c);
        p.min_r = std::min(p.min_r, r), p.max_r = std::max(p.max_r, r);
      }
    };
    extend(p.exterior);
    for (const auto& h : p.holes) extend(h);
    polygons_.push_back(std::move(p));
  }
  grid_cols_ = (cols_ + cell_px_ - 1) / cell_px_;
  grid_rows_ = (rows_ + cell_px_ - 1) / cell_px_;
  grid_.resize(static_cast<std::size_t>(grid_cols_ * grid_rows_));
  for (std::size_t i = 0; i < polygons_.size(); ++i) {
    const auto& p = polygons_[i];
    const std::int64_t c0 = std::clamp<std::int64_t>(p.min_c / cell_px_, 0, grid_cols_ - 1);
    const std::int64_t c1 = std::clamp<std::int64_t>(p.max_c / cell_px_, 0, grid_cols_ - 1);
    const std::int64_t r0 = std::clamp<std::int64_t>(p.min_r / cell_px_, 0, grid_rows_ - 1);
    const std::int64_t r1 = std::clamp<std::int64_t>(p.max_r / cell_px_, 0, grid_rows_ - 1);
    if (p.max_c < 0 || p.max_r < 0 || p.min_c >= cols_ || p.min_r >= rows_) continue;
    for (std::int64_t gr = r0; gr <= r1; ++gr)
      for (std::int64_t gc = c0; gc <= c1; ++gc)
        grid_[static_cast<std::size_t>(gr * grid_cols_ + gc)].push_back(static_cast<std::uint32_t>(i));
  }
}

int PolygonDrivableArea::effect(const Rasterised& p, std::int64_t c, std::int64_t r) {
  // The bounds hold the holes too (a rounded hole may poke out of the exterior).
  if (c < p.min_c || c > p.max_c || r < p.min_r || r > p.max_r) return -1;
  // Holes are drawn after the exterior: a point on or in one is cleared.
  for (const auto& h : p.holes) {
    if (inside_or_on(h, c, r)) return 0;
  }
  return inside_or_on(p.exterior, c, r) ? 1 : -1;
}

bool PolygonDrivableArea::contains(double x_m, double y_m) const {
  const MaskPixel px = devkit_mask_pixel(x_m, y_m, pixels_per_meter_);
  if (px.row < 0 || px.col < 0 || px.row >= rows_ || px.col >= cols_) return false;
  const auto& cell = grid_[static_cast<std::size_t>((px.row / cell_px_) * grid_cols_ + px.col / cell_px_)];
  // The last polygon drawn that touches the pixel decides.
  for (auto it = cell.rbegin(); it != cell.rend(); ++it) {
    const int e = effect(polygons_[*it], px.col, px.row);
    if (e >= 0) return e == 1;
  }
  return false;
}

DrivablePolygons devkit_drivable_polygons(const std::filesystem::path& dataroot, const std::string& map,
                                          std::string_view how_to_skip) {
  namespace ns = data::nuscenes;
  const auto expansion = ns::MapExpansion::load(dataroot, map);
  auto extent = devkit_map_extent(map);
  if (!extent) {
    const auto [width_m, height_m] = expansion.canvas_edge_m();
    if (!(width_m > 0.0) || !(height_m > 0.0)) {
      throw InputError("map '" + map + "': not one of the four nuScenes maps and its expansion file has no " +
                       "positive canvas_edge to take the extent from (" + std::string(how_to_skip) + ")");
    }
    extent = MapExtent{width_m, height_m};
  }
  DrivablePolygons out{{}, *extent};
  for (const auto& e : expansion.elements(ns::MapLayer::kDrivableArea)) {
    for (std::uint32_t i : e.polygons) {
      out.polygons.push_back({expansion.polygons()[i].exterior, expansion.polygons()[i].holes});
    }
  }
  return out;
}

std::unique_ptr<PolygonDrivableArea> load_polygon_drivable_area(const std::filesystem::path& dataroot,
                                                                const std::string& map,
                                                                std::string_view how_to_skip) {
  auto [polygons, extent] = devkit_drivable_polygons(dataroot, map, how_to_skip);
  return std::make_unique<PolygonDrivableArea>(std::move(polygons), extent);
}

}  // namespace covernet::eval
