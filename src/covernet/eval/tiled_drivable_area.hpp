#pragma once
// The devkit's drivable-area mask, exactly, without building it: rendered tile by tile
// around the tested points, in a bounded cache.
//
// The devkit's OffRoadRate looks points up in NuScenesMap.get_map_mask(None, 0,
// ['drivable_area'], None)[0]: the whole map at 10 px/m (boston-seaport 21181 x 29795
// pixels). That mask is, for each drivable_area record in file order and each of its
// polygons in polygon_tokens order: the polygon clipped to the map's extent, moved by
// (-W/2, -H/2) and back by (W/2, H/2), scaled by (cols / W, rows / H), its vertices rounded
// half to even, then cv2.fillPoly(mask, [exterior], 1) and cv2.fillPoly(mask, holes, 0).
// Here each polygon's vertices go through the same double arithmetic and rounding once,
// and a tile is filled with fill_poly_window (OpenCV's fill, clipped against the whole
// canvas), so every pixel equals the devkit's mask.
//
// Not repeated: shapely's clipping of a polygon to the map extent. No drivable_area
// vertex of the four nuScenes maps lies outside its extent (checked by a test on the
// shared maps), and the clip then only re-orders a ring, which fillPoly ignores. A
// polygon of another map that crosses its extent is filled unclipped.

#include <cstdint>
#include <filesystem>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "covernet/eval/fill_poly_window.hpp"
#include "covernet/eval/off_road.hpp"
#include "covernet/eval/polygon_drivable_area.hpp"

namespace covernet::eval {

struct TileCacheOptions {
  std::int64_t tile_px = 256;    // tile side, pixels (25.6 m at 10 px/m)
  std::size_t max_tiles = 256;   // cache bound: 256 tiles of 256 x 256 bytes = 16 MiB
};

class TiledDrivableArea final : public DrivableArea {
 public:
  // `polygons` in the devkit's drawing order (as PolygonDrivableArea). Throws InputError
  // for a ring of < 3 vertices, a non-finite or huge coordinate, or an empty extent.
  TiledDrivableArea(std::vector<DrivablePolygon> polygons, MapExtent extent, TileCacheOptions cache = {});

  // The devkit's pixel (devkit_mask_pixel at 10 px/m) of the devkit's mask. Thread-safe.
  bool contains(double x_m, double y_m) const override;

  // The mask's pixels in `window` (row-major, 1 = drivable), rendered afresh; pixels
  // outside the canvas are 0. For tests and pictures.
  std::vector<std::uint8_t> render(const PixelWindow& window) const;

  std::int64_t rows() const { return rows_; }
  std::int64_t cols() const { return cols_; }
  std::size_t tiles_rendered() const;  // since construction, evictions included
  std::size_t tiles_cached() const;

 private:
  struct Polygon {
    std::vector<LatticePoint> exterior;  // closed as shapely's coords are (first repeated)
    std::vector<std::vector<LatticePoint>> holes;
    std::int64_t min_c, min_r, max_c, max_r;  // bounds of all rings
  };
  const std::vector<std::uint8_t>& tile(std::int64_t tile_row, std::int64_t tile_col) const;

  std::vector<Polygon> polygons_;
  std::int64_t rows_, cols_;
  TileCacheOptions cache_options_;

  mutable std::mutex mutex_;
  // Least recently used first; the map points into the list.
  mutable std::list<std::pair<std::int64_t, std::vector<std::uint8_t>>> lru_;
  mutable std::unordered_map<std::int64_t, decltype(lru_)::iterator> tiles_;
  mutable std::size_t rendered_ = 0;
};

// The devkit's drivable area of `map` in `dataroot` (as load_polygon_drivable_area, with
// the same extents and messages), exact pixel for pixel. This is what `covernet
// evaluate` and the experiment use.
std::unique_ptr<TiledDrivableArea> load_tiled_drivable_area(const std::filesystem::path& dataroot,
                                                            const std::string& map, std::string_view how_to_skip,
                                                            TileCacheOptions cache = {});

}  // namespace covernet::eval
