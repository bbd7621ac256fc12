#include "covernet/eval/polygon_drivable_area.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "devkit_fixtures.hpp"

namespace covernet::eval {
namespace {

DrivablePolygon square(double x0, double y0, double side) {
  return {{{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}}, {}};
}

TEST(DevkitMapExtent, HardCodedSizes) {
  EXPECT_EQ(devkit_map_extent("boston-seaport")->width_m, 2979.5);
  EXPECT_EQ(devkit_map_extent("singapore-queenstown")->height_m, 3687.1);
  EXPECT_FALSE(devkit_map_extent("atlantis").has_value());
}

TEST(PolygonDrivableArea, PixelsOfRoundedPolygonsEdgesIncluded) {
  // A 1 m square at (1, 1): lattice points 10..20 in both axes, edges included.
  const PolygonDrivableArea area({square(1.0, 1.0, 1.0)}, {10.0, 10.0});
  EXPECT_TRUE(area.contains(1.0, 1.0));
  EXPECT_TRUE(area.contains(2.05, 1.5));   // pixel 20: on the edge
  EXPECT_FALSE(area.contains(2.1, 1.5));   // pixel 21
  EXPECT_FALSE(area.contains(0.99, 1.5));  // pixel 9
  // Vertices round half to even at 10 px/m: 1.04 m -> 10.4 -> 10.
  const PolygonDrivableArea rounded({square(1.04, 1.04, 1.0)}, {10.0, 10.0});
  EXPECT_TRUE(rounded.contains(1.0, 1.0));
  // Outside the devkit's mask extent nothing is drivable.
  const PolygonDrivableArea big({square(-5.0, -5.0, 20.0)}, {10.0, 10.0});
  EXPECT_TRUE(big.contains(-0.05, 0.5));  // int(-0.5) = 0: still column 0
  EXPECT_FALSE(big.contains(-0.1, 0.5));
  EXPECT_FALSE(big.contains(10.0, 0.5));  // column 100 of 100
}

TEST(PolygonDrivableArea, HolesClearAndLaterPolygonsRefill) {
  DrivablePolygon with_hole = square(0.0, 0.0, 4.0);
  with_hole.holes.push_back({{1, 1}, {3, 1}, {3, 3}, {1, 3}});
  const PolygonDrivableArea one({with_hole}, {10.0, 10.0});
  EXPECT_TRUE(one.contains(0.5, 0.5));
  EXPECT_FALSE(one.contains(2.0, 2.0));
  EXPECT_FALSE(one.contains(1.0, 2.0));  // the hole's edge is cleared too
  // A later polygon over the hole fills it again; an earlier one does not.
  const PolygonDrivableArea later({with_hole, square(1.5, 1.5, 1.0)}, {10.0, 10.0});
  EXPECT_TRUE(later.contains(2.0, 2.0));
  const PolygonDrivableArea earlier({square(1.5, 1.5, 1.0), with_hole}, {10.0, 10.0});
  EXPECT_FALSE(earlier.contains(2.0, 2.0));
  EXPECT_THROW(PolygonDrivableArea({{{{0, 0}, {1, 1}}, {}}}, {10.0, 10.0}), InputError);
}

// The devkit's own boston-seaport mask around scene-0103, pixel by pixel.
TEST(PolygonDrivableArea, AgreesWithTheDevkitMaskOffBoundaries) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/expansion/boston-seaport.json");
  // The devkit's raster is map data: it is not kept in the repository. Make it locally
  // with tests/eval/fixtures/make_devkit_fixtures.py (needs the devkit) to run this.
  if (!std::filesystem::exists(testing::eval_fixture("drivable_crop_scene-0103.json"))) {
    GTEST_SKIP() << "local fixture absent: " << testing::eval_fixture("drivable_crop_scene-0103.json")
                 << " (map data, not in the repository; make it with make_devkit_fixtures.py)";
  }
  const auto crop_json = testing::read_json(testing::eval_fixture("drivable_crop_scene-0103.json"));
  const testing::CroppedDevkitMask devkit(crop_json);
  const auto map = data::nuscenes::MapExpansion::load(testing::shared_data() / "nuscenes-mini-real",
                                                      "boston-seaport");
  std::vector<DrivablePolygon> polygons;
  for (const auto& e : map.elements(data::nuscenes::MapLayer::kDrivableArea)) {
    for (std::uint32_t i : e.polygons) polygons.push_back({map.polygons()[i].exterior, map.polygons()[i].holes});
  }
  const PolygonDrivableArea ours(std::move(polygons), *devkit_map_extent("boston-seaport"));
  const auto row0 = crop_json.at("row0").get<std::int64_t>(), col0 = crop_json.at("col0").get<std::int64_t>();
  const auto rows = crop_json.at("rows").get<std::int64_t>(), cols = crop_json.at("cols").get<std::int64_t>();
  std::size_t differ = 0, differ_inside = 0, drivable = 0, only_devkit = 0;
  for (std::int64_t r = 0; r < rows; ++r) {
    for (std::int64_t c = 0; c < cols; ++c) {
      const double x = (double(col0 + c) + 0.5) / 10.0, y = (double(row0 + r) + 0.5) / 10.0;
      const bool theirs = devkit.contains(x, y);
      drivable += theirs;
      if (ours.contains(x, y) == theirs) continue;
      ++differ;
      only_devkit += theirs;
      // A disagreement away from the boundary (all 8 neighbours agree with the devkit's
      // pixel) would be a semantic error, not cv2's edge rasterisation.
      bool boundary = false;
      for (int dr = -1; dr <= 1 && !boundary; ++dr)
        for (int dc = -1; dc <= 1 && !boundary; ++dc) {
          if (r + dr < 0 || c + dc < 0 || r + dr >= rows || c + dc >= cols) continue;
          boundary = devkit.contains(x + dc / 10.0, y + dr / 10.0) != theirs;
        }
      differ_inside += !boundary;
    }
  }
  std::cout << "devkit mask crop: " << rows * cols << " pixels, " << drivable << " drivable, " << differ
            << " differ (" << only_devkit << " drivable only for the devkit; all on the boundary: "
            << (differ_inside == 0 ? "yes" : "no") << ")\n";
  EXPECT_GT(drivable, 10000u);
  EXPECT_EQ(differ_inside, 0u);
  EXPECT_LT(double(differ), 0.01 * double(drivable));
}

}  // namespace
}  // namespace covernet::eval
