#include "covernet/eval/tiled_drivable_area.hpp"

#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "devkit_fixtures.hpp"

namespace covernet::eval {
namespace {

DrivablePolygon square(double x0, double y0, double side) {
  return {{{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}}, {}};
}

TEST(TiledDrivableArea, LatticePointsOfTheRoundedPolygonEdgesIncluded) {
  // A 1 m square at (1, 1) on a 10 m map: lattice points 10..20 in both axes.
  const TiledDrivableArea area({square(1.0, 1.0, 1.0)}, {10.0, 10.0});
  EXPECT_EQ(area.rows(), 100);
  EXPECT_EQ(area.cols(), 100);
  EXPECT_TRUE(area.contains(1.0, 1.0));
  EXPECT_TRUE(area.contains(2.05, 1.5));   // column 20: on the edge
  EXPECT_FALSE(area.contains(2.1, 1.5));   // column 21
  EXPECT_FALSE(area.contains(0.99, 1.5));  // column 9
  // Vertices round half to even: 1.25 m -> 12.5 -> 12, 1.75 m -> 17.5 -> 18.
  const TiledDrivableArea rounded({square(1.25, 1.25, 0.5)}, {10.0, 10.0});
  EXPECT_TRUE(rounded.contains(1.2, 1.5));   // column 12
  EXPECT_FALSE(rounded.contains(1.1, 1.5));  // column 11
  EXPECT_TRUE(rounded.contains(1.8, 1.5));   // column 18
  EXPECT_FALSE(rounded.contains(1.9, 1.5));  // column 19
  // The mask ends at the extent; int() truncation puts -0.05 m in column 0.
  const TiledDrivableArea big({square(-5.0, -5.0, 20.0)}, {10.0, 10.0});
  EXPECT_TRUE(big.contains(-0.05, 0.5));
  EXPECT_FALSE(big.contains(-0.1, 0.5));
  EXPECT_FALSE(big.contains(10.0, 0.5));  // column 100 of 100
}

TEST(TiledDrivableArea, HolesClearAndLaterPolygonsRefill) {
  DrivablePolygon with_hole = square(0.0, 0.0, 4.0);
  with_hole.holes.push_back({{1, 1}, {3, 1}, {3, 3}, {1, 3}});
  const TiledDrivableArea one({with_hole}, {10.0, 10.0});
  EXPECT_TRUE(one.contains(0.5, 0.5));
  EXPECT_FALSE(one.contains(2.0, 2.0));
  EXPECT_FALSE(one.contains(1.0, 2.0));  // the hole's edge is cleared too
  const TiledDrivableArea later({with_hole, square(1.5, 1.5, 1.0)}, {10.0, 10.0});
  EXPECT_TRUE(later.contains(2.0, 2.0));
  const TiledDrivableArea earlier({square(1.5, 1.5, 1.0), with_hole}, {10.0, 10.0});
  EXPECT_FALSE(earlier.contains(2.0, 2.0));
  EXPECT_THROW(TiledDrivableArea({{{{0, 0}, {1, 1}}, {}}}, {10.0, 10.0}), InputError);
  EXPECT_THROW(TiledDrivableArea({}, {0.0, 10.0}), InputError);
  EXPECT_THROW(TiledDrivableArea({}, {10.0, 10.0}, {0, 4}), InputError);
}

// Random polygons with holes: every pixel looked up through small tiles in a cache that
// keeps evicting equals the whole canvas rendered at once, from any thread.
TEST(TiledDrivableArea, TilesInABoundedCacheEqualTheWholeMask) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-2.0, 14.0), size(0.3, 6.0);
  std::vector<DrivablePolygon> polygons;
  for (int i = 0; i < 12; ++i) {
    const double x = coord(rng), y = coord(rng), s = size(rng);
    DrivablePolygon p{{{x, y}, {x + s, y + 0.3 * s}, {x + 0.8 * s, y + s}, {x - 0.2 * s, y + 0.7 * s}}, {}};
    if (i % 3 == 0) p.holes.push_back({{x + 0.3 * s, y + 0.3 * s}, {x + 0.5 * s, y + 0.35 * s}, {x + 0.4 * s, y + 0.6 * s}});
    polygons.push_back(p);
  }
  const MapExtent extent{12.3, 11.7};
  const TiledDrivableArea whole(polygons, extent);
  const TiledDrivableArea tiled(polygons, extent, {13, 5});
  const auto mask = whole.render({0, 0, whole.rows(), whole.cols()});
  std::size_t drivable = 0;
  for (auto v : mask) drivable += v;
  ASSERT_GT(drivable, 2000u);
  ASSERT_LT(drivable, mask.size() - 2000u);
  auto check_all = [&](int stride, int offset, int* mismatches) {
    for (std::int64_t r = offset; r < whole.rows(); r += stride)
      for (std::int64_t c = 0; c < whole.cols(); ++c) {
        const double x = (double(c) + 0.5) / 10.0, y = (double(r) + 0.5) / 10.0;
        *mismatches += tiled.contains(x, y) != (mask[static_cast<std::size_t>(r * whole.cols() + c)] != 0);
      }
  };
  int a = 0, b = 0;
  std::thread other([&] { check_all(2, 1, &b); });
  check_all(2, 0, &a);
  other.join();
  EXPECT_EQ(a + b, 0);
  EXPECT_LE(tiled.tiles_cached(), 5u);
  EXPECT_GT(tiled.tiles_rendered(), 5u * 2);  // the bound made it render tiles again
}

// The four nuScenes maps: no drivable_area vertex lies outside the devkit's extent, so
// the clip that shapely applies before filling is the identity (see the header).
TEST(TiledDrivableArea, NuScenesDrivableVerticesLieInsideTheExtent) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/expansion/boston-seaport.json");
  for (const char* map : {"boston-seaport", "singapore-onenorth", "singapore-hollandvillage", "singapore-queenstown"}) {
    const auto [polygons, extent] =
        devkit_drivable_polygons(testing::shared_data() / "nuscenes-mini-real", map, "test");
    ASSERT_FALSE(polygons.empty()) << map;
    for (const auto& p : polygons) {
      auto inside = [&](const std::vector<geometry::Vec2>& ring) {
        for (const auto& v : ring) {
          EXPECT_TRUE(v.x >= 0 && v.x <= extent.width_m && v.y >= 0 && v.y <= extent.height_m)
              << map << " vertex " << v.x << ", " << v.y;
        }
      };
      inside(p.exterior);
      for (const auto& h : p.holes) inside(h);
    }
  }
}

// The devkit's own boston-seaport mask around scene-0103, pixel by pixel: equal
// everywhere (PolygonDrivableArea differs on 1,186 boundary pixels of it).
TEST(TiledDrivableArea, EqualsTheDevkitMaskPixelForPixel) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/expansion/boston-seaport.json");
  const auto crop_path = testing::eval_fixture("drivable_crop_scene-0103.json");
  if (!std::filesystem::exists(crop_path)) {
    GTEST_SKIP() << "local fixture absent: " << crop_path
                 << " (map data, not in the repository; make it with make_devkit_fixtures.py)";
  }
  const auto crop_json = testing::read_json(crop_path);
  const testing::CroppedDevkitMask devkit(crop_json);
  const auto area = load_tiled_drivable_area(testing::shared_data() / "nuscenes-mini-real", "boston-seaport", "test");
  const auto row0 = crop_json.at("row0").get<std::int64_t>(), col0 = crop_json.at("col0").get<std::int64_t>();
  const auto rows = crop_json.at("rows").get<std::int64_t>(), cols = crop_json.at("cols").get<std::int64_t>();
  std::size_t differ = 0, drivable = 0;
  for (std::int64_t r = 0; r < rows; ++r) {
    for (std::int64_t c = 0; c < cols; ++c) {
      const double x = (double(col0 + c) + 0.5) / 10.0, y = (double(row0 + r) + 0.5) / 10.0;
      const bool theirs = devkit.contains(x, y);
      drivable += theirs;
      differ += area->contains(x, y) != theirs;
    }
  }
  std::cout << "devkit mask crop: " << rows * cols << " pixels, " << drivable << " drivable, " << differ
            << " differ\n";
  EXPECT_GT(drivable, 10000u);
  EXPECT_EQ(differ, 0u);
}

// A 25-mode submission over mini_val whose modes sit on the drivable area's edge
// (fixtures/make_offroad_edges_fixture.py): every mode's verdict and every prediction's
// OffRoadRate equal the devkit's. The polygon test, which the devkit's cv2 raster
// contradicts on edge pixels, gets some of them wrong: the fixture can tell them apart.
TEST(TiledDrivableArea, EveryModeOfAnEdgeSubmissionJudgedAsTheDevkitJudgesIt) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/expansion/boston-seaport.json");
  const auto fixture = testing::read_json(testing::eval_fixture("offroad_edges_mini_val.json"));
  const auto dataroot = testing::shared_data() / "nuscenes-mini-real";
  std::map<std::string, std::unique_ptr<TiledDrivableArea>> tiled;
  std::map<std::string, std::unique_ptr<PolygonDrivableArea>> polygon;
  std::size_t modes = 0, off = 0, mode_mismatches = 0, rate_mismatches = 0, polygon_mismatches = 0;
  for (const auto& p : fixture.at("predictions")) {
    const auto map = p.at("map").get<std::string>();
    if (!tiled.count(map)) {
      tiled[map] = load_tiled_drivable_area(dataroot, map, "test");
      polygon[map] = load_polygon_drivable_area(dataroot, map, "test");
    }
    predict::Prediction prediction;
    prediction.instance_token = p.at("instance").get<std::string>();
    prediction.sample_token = p.at("sample").get<std::string>();
    for (const auto& q : p.at("points")) {
      prediction.modes.emplace_back(12, geometry::Vec2{q.at(0).get<double>(), q.at(1).get<double>()});
    }
    for (const auto& path : p.at("paths")) {
      predict::Trajectory t;
      for (const auto& q : path) t.push_back({q.at(0).get<double>(), q.at(1).get<double>()});
      prediction.modes.push_back(std::move(t));
    }
    prediction.probabilities.assign(prediction.modes.size(), 1.0);
    const auto& devkit = p.at("off_road");
    ASSERT_EQ(devkit.size(), prediction.modes.size());
    for (std::size_t m = 0; m < prediction.modes.size(); ++m) {
      const bool theirs = devkit.at(m).get<bool>();
      ++modes;
      off += theirs;
      mode_mismatches += mode_off_road(prediction.modes[m], *tiled[map]) != theirs;
      polygon_mismatches += mode_off_road(prediction.modes[m], *polygon[map]) != theirs;
    }
    rate_mismatches += off_road_rate(prediction, *tiled[map]) != p.at("off_road_rate").get<double>();
  }
  std::cout << modes << " modes on the drivable area's edge, " << off << " off-road for the devkit; "
            << "tiled mask disagrees on " << mode_mismatches << ", polygon test on " << polygon_mismatches << "\n";
  EXPECT_EQ(modes, 61u * 25u);
  EXPECT_GT(off, modes / 4);
  EXPECT_LT(off, modes - modes / 4);
  EXPECT_EQ(mode_mismatches, 0u);
  EXPECT_EQ(rate_mismatches, 0u);
  EXPECT_GT(polygon_mismatches, 0u);
}

}  // namespace
}  // namespace covernet::eval
