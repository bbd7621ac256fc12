#pragma once
// The devkit's drivable-area test (see off_road.hpp) computed from the map's polygons
// instead of a whole-map raster (boston-seaport's would be 21181 x 29795 pixels).
//
// The devkit rasterises, for each drivable_area polygon in map order, its exterior with
// cv2.fillPoly(.., 1) and then its holes with cv2.fillPoly(.., 0), vertices scaled to
// 10 px/m and rounded to integers; a tested point is the pixel (int(10 y), int(10 x)).
// We test that pixel's lattice point against the same rounded polygons, edges
// included (cv2 fills edge pixels too), the LAST polygon touching the point deciding (a
// later hole clears, a later exterior refills). This equals the devkit's mask except on
// pixels cut by a polygon edge, where cv2's edge rasterisation decides; and the devkit's
// clipping of polygons to the map's extent is not repeated (it changes nothing inside
// the extent but the rounding of the clipped edges).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <optional>
#include <string_view>
#include <vector>

#include "covernet/eval/off_road.hpp"
#include "covernet/geometry/pose2.hpp"

namespace covernet::eval {

// A drivable-area polygon in global metres: exterior ring and holes, not closed.
struct DrivablePolygon {
  std::vector<geometry::Vec2> exterior;
  std::vector<std::vector<geometry::Vec2>> holes;
};

// The map extent the devkit hard-codes in get_map_mask (width along x, height along
// y, metres); its mask has round(10 h) rows and round(10 w) columns.
struct MapExtent {
  double width_m = 0.0, height_m = 0.0;
};
std::optional<MapExtent> devkit_map_extent(std::string_view map_name);

class PolygonDrivableArea final : public DrivableArea {
 public:
  // `polygons` in the devkit's drawing order: drivable_area records in file order, each
  // record's polygon_tokens in order. Throws InputError for a polygon of < 3 vertices or
  // a non-finite coordinate.
  PolygonDrivableArea(std::vector<DrivablePolygon> polygons, MapExtent extent, double pixels_per_meter = 10.0);
  bool contains(double x_m, double y_m) const override;

 private:
  using Ring = std::vector<std::pair<std::int64_t, std::int64_t>>;  // pixel lattice
  struct Rasterised {
    Ring exterior;
    std::vector<Ring> holes;
    std::int64_t min_c, min_r, max_c, max_r;  // bounds of all rings, pixels
  };
  // -1: the polygon leaves the lattice point alone; 0: clears it; 1: fills it.
  static int effect(const Rasterised& p, std::int64_t c, std::int64_t r);

  std::vector<Rasterised> polygons_;
  std::int64_t rows_, cols_;
  double pixels_per_meter_;
  // Uniform grid over the lattice: polygon indices (ascending) whose bounds meet a cell.
  std::int64_t cell_px_ = 256, grid_cols_ = 0, grid_rows_ = 0;
  std::vector<std::vector<std::uint32_t>> grid_;
};

// The devkit's drivable area of `map` in `dataroot`: its expansion's drivable_area
// polygons in drawing order, with the extent of the four nuScenes maps or, for any other
// (synthetic) map, its file's canvas_edge. InputError when neither gives a positive
// extent; the message ends with `how_to_skip` (what the caller's user can do instead).
struct DrivablePolygons {
  std::vector<DrivablePolygon> polygons;
  MapExtent extent;
};
DrivablePolygons devkit_drivable_polygons(const std::filesystem::path& dataroot, const std::string& map,
                                          std::string_view how_to_skip);

// PolygonDrivableArea of devkit_drivable_polygons (tiled_drivable_area.hpp has the exact
// one that evaluation uses).
std::unique_ptr<PolygonDrivableArea> load_polygon_drivable_area(const std::filesystem::path& dataroot,
                                                                const std::string& map,
                                                                std::string_view how_to_skip);

}  // namespace covernet::eval
