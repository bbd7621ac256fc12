// The rasterizer on a hand-made world (raster_world.hpp): where things land, in which
// colour, in which order, for both paths and both fades; parameters and errors; threads.

#include "covernet/raster/rasterizer.hpp"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "raster_world.hpp"

namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using covernet::InputError;
using covernet::raster::FadeMode;
using covernet::raster::Image;
using covernet::raster::Rasterizer;
using covernet::raster::RasterOptions;
using covernet::testing::RasterWorld;
using Rgb8 = std::array<int, 3>;

Rgb8 at(const Image& im, int row, int col) {
  const std::size_t i = (static_cast<std::size_t>(row) * im.cols + col) * 3;
  return {im.rgb[i], im.rgb[i + 1], im.rgb[i + 2]};
}

constexpr Rgb8 kBlack{0, 0, 0}, kWhite{255, 255, 255}, kCrossing{119, 136, 153}, kWalkway{0, 0, 255};
constexpr Rgb8 kRed{255, 0, 0}, kYellow{255, 255, 0}, kOrange{255, 153, 51}, kViolet{204, 0, 204};
// color_by_yaw: hue (angle_diff(agent, lane) + pi) / 2pi. Lane A along the agent: hue 1/2,
// hsv(0.5, 1, 1) = (0, 1, 1). Lane B at +90 degrees: angle_diff = -pi/2, hue 1/4,
// hsv(0.25, 1, 1) = (0.5, 1, 0) -> 127.5 truncated.
constexpr Rgb8 kLaneAlong{0, 255, 255}, kLaneLeft{127, 255, 0};

class RasterTest : public ::testing::TestWithParam<bool> {  // parameter: devkit_parity
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(covernet::testing::temp_dir("raster_world"));
    RasterWorld().write_all(*root_);
    tables_ = new ns::Tables(ns::Tables::load(*root_, "v1.0-tiny"));
  }
  static void TearDownTestSuite() {
    delete tables_;
    fs::remove_all(*root_);
    delete root_;
  }
  RasterOptions params(FadeMode fade = FadeMode::kValue) const {
    RasterOptions p;
    p.fade = fade;
    p.devkit_parity = GetParam();
    return p;
  }
  static fs::path* root_;
  static ns::Tables* tables_;
};
fs::path* RasterTest::root_ = nullptr;
ns::Tables* RasterTest::tables_ = nullptr;

TEST_P(RasterTest, MapLayersLandWhereTheAgentFrameSays) {
  const Rasterizer r(*tables_, params());
  const Image im = r.render(RasterWorld::agent(0));
  ASSERT_EQ(im.rows, 500);
  ASSERT_EQ(im.cols, 500);
  // Drivable square: ahead 10..20 m, 5 m either side -> rows 200..300, cols 200..300.
  EXPECT_EQ(at(im, 220, 230), kWhite);
  EXPECT_EQ(at(im, 290, 290), kWhite);
  EXPECT_EQ(at(im, 220, 196), kBlack);  // 0.4 m beyond its left edge
  EXPECT_EQ(at(im, 196, 250), kBlack);  // beyond its far edge
  // Ped crossing over the drivable area (rows 240..260), its hole showing the drivable
  // area beneath (the devkit clears holes in the crossing's own mask).
  EXPECT_EQ(at(im, 242, 220), kCrossing);
  EXPECT_EQ(at(im, 250, 270), kCrossing);
  EXPECT_EQ(at(im, 250, 250), kWhite);
  // Walkway behind: rows 460..480, cols 50..450.
  EXPECT_EQ(at(im, 470, 100), kWalkway);
  EXPECT_EQ(at(im, 470, 40), kBlack);
  // Lanes: A straight ahead (col 250, rows 50..150), B across at row 100; B is the later
  // record, drawn over A where they cross.
  EXPECT_EQ(at(im, 130, 250), kLaneAlong);
  EXPECT_EQ(at(im, 100, 180), kLaneLeft);
  EXPECT_EQ(at(im, 100, 250), kLaneLeft);
  EXPECT_EQ(at(im, 130, 256), kBlack);  // 5 px wide: 0.6 m off the centerline is clear
}

TEST_P(RasterTest, AgentsBoxesAndColours) {
  const Rasterizer r(*tables_, params());
  const Image im = r.render(RasterWorld::agent(0));
  // The target (red) at row 400, col 250: 1.9 m wide (cols 240.5..259.5), 4.5 m long
  // (rows 377.5..422.5), heading up.
  EXPECT_EQ(at(im, 400, 250), kRed);
  EXPECT_EQ(at(im, 400, 256), kRed);
  EXPECT_EQ(at(im, 380, 250), kRed);
  EXPECT_EQ(at(im, 420, 246), kRed);
  EXPECT_EQ(at(im, 400, 264), kBlack);
  EXPECT_EQ(at(im, 372, 250), kBlack);
  // Truck at (20, 10): 20 m ahead, 10 m left -> row 200, col 150; 8 m long along +x
  // (rows 160..240), 2.5 m wide (cols 137.5..162.5).
  EXPECT_EQ(at(im, 200, 150), kYellow);
  EXPECT_EQ(at(im, 170, 158), kYellow);
  // Pedestrian at (10, -10): row 300, col 350. Barrier at (5, 15): row 350, col 100.
  EXPECT_EQ(at(im, 300, 350), kOrange);
  EXPECT_EQ(at(im, 350, 100), kViolet);
  // The barrier's yaw 0 is the agent's heading: its 2 m length runs up the image, its
  // 0.5 m width across.
  EXPECT_EQ(at(im, 350 - 8, 100), kViolet);
  EXPECT_EQ(at(im, 350, 100 + 8), kBlack);
}

TEST_P(RasterTest, HistoryFadesWithAge) {
  // Sample 2: the target at (11, 1), yaw 0.3, with 1 s of history: (5, 0) 0.5 s ago
  // and (0, 0) 1 s ago. In its frame (forward (cos .3, sin .3), right (sin .3, -cos .3)):
  // (5, 0) is 6.03 m behind, 0.82 m left -> row 460.3, col 241.8; (0, 0) is 10.80 m
  // behind, 2.30 m left -> row 508.0, col 227.0 (so 20 m behind are kept in view).
  RasterOptions p = params(FadeMode::kValue);
  p.behind_m = 20.0;
  ASSERT_EQ(p.rows(), 600);
  const Image value = Rasterizer(*tables_, p).render(RasterWorld::agent(2));
  ASSERT_EQ(value.rows, 600);
  // Value fade (the devkit): value 0.4 -> 0.7 -> 1 of 255: 102, 178.5, 255.
  EXPECT_EQ(at(value, 400, 250), kRed);
  EXPECT_EQ(at(value, 460, 242), (Rgb8{178, 0, 0}));
  EXPECT_EQ(at(value, 508, 227), (Rgb8{102, 0, 0}));
  // Saturation fade (the paper): saturation 0.4 -> 0.7 -> 1 of the colour's own,
  // value kept: (255, 153, 153), (255, 76.5, 76.5), red.
  p.fade = FadeMode::kSaturation;
  const Image saturation = Rasterizer(*tables_, p).render(RasterWorld::agent(2));
  EXPECT_EQ(at(saturation, 400, 250), kRed);
  EXPECT_EQ(at(saturation, 460, 242), (Rgb8{255, 76, 76}));
  EXPECT_EQ(at(saturation, 508, 227), (Rgb8{255, 153, 153}));
  // No history: only the present box.
  p.history_s = 0.0;
  const Image none = Rasterizer(*tables_, p).render(RasterWorld::agent(2));
  EXPECT_EQ(at(none, 400, 250), kRed);
  EXPECT_EQ(at(none, 460, 242), kBlack);  // (5, 0.2) global: no map there
}

TEST_P(RasterTest, RenderIntoEqualsRenderAndChecksTheBuffer) {
  const Rasterizer r(*tables_, params());
  const Image im = r.render(RasterWorld::agent(1));
  std::vector<std::uint8_t> buffer(500 * 500 * 3, 7);
  r.render_into(RasterWorld::agent(1), buffer);
  EXPECT_EQ(buffer, im.rgb);
  std::vector<std::uint8_t> small(100);
  EXPECT_THROW(r.render_into(RasterWorld::agent(1), small), std::invalid_argument);
}

// render_into with a history of its own: the image of a rasterizer built with that
// history (here none, as history dropout asks, and 0.5 s), from the same map cache; the
// 1 s default's render is untouched by it. Sample 2 has 1 s of history (see above).
TEST_P(RasterTest, RenderIntoWithItsOwnHistory) {
  const Rasterizer r(*tables_, params());
  std::vector<std::uint8_t> buffer(500 * 500 * 3);
  for (double history_s : {0.0, 0.5}) {
    RasterOptions p = params();
    p.history_s = history_s;
    r.render_into(RasterWorld::agent(2), buffer, history_s);
    EXPECT_EQ(buffer, Rasterizer(*tables_, p).render(RasterWorld::agent(2)).rgb) << "history " << history_s;
  }
  r.render_into(RasterWorld::agent(2), buffer, 0.0);
  EXPECT_NE(buffer, r.render(RasterWorld::agent(2)).rgb);  // the history boxes are gone
  EXPECT_THROW(r.render_into(RasterWorld::agent(2), buffer, -1.0), std::invalid_argument);
  EXPECT_THROW(r.render_into(RasterWorld::agent(2), buffer, std::nan("")), std::invalid_argument);
}

TEST_P(RasterTest, ThreadsGiveTheSameImages) {
  const Rasterizer r(*tables_, params());  // maps not loaded yet: the threads race to load
  std::vector<Image> serial;
  for (int s = 0; s < 3; ++s) serial.push_back(Rasterizer(*tables_, params()).render(RasterWorld::agent(s)));
  std::vector<std::vector<Image>> got(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 6; ++k) got[t].push_back(r.render(RasterWorld::agent((t + k) % 3)));
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) {
    for (int k = 0; k < 6; ++k) EXPECT_EQ(got[t][k].rgb, serial[(t + k) % 3].rgb) << t << " " << k;
  }
}

TEST_P(RasterTest, UnknownTokenIsAnInputError) {
  const Rasterizer r(*tables_, params());
  EXPECT_THROW(r.render("nonsense"), InputError);
  EXPECT_THROW(r.render(RasterWorld::instance() + "_" + covernet::testing::tiny_token('b', 99)), InputError);
}

INSTANTIATE_TEST_SUITE_P(Paths, RasterTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "DevkitParity" : "Fast"; });

TEST(RasterErrors, MissingMapAndUnknownCategory) {
  const fs::path root = covernet::testing::temp_dir("raster_errors");
  RasterWorld world;
  world.tables["category"][1]["name"] = "flat.driveable_surface";  // the truck's category
  world.write_all(root);
  const auto tables = ns::Tables::load(root, "v1.0-tiny");
  for (bool parity : {false, true}) {
    RasterOptions p;
    p.devkit_parity = parity;
    const Rasterizer r(tables, p);
    try {
      r.render(RasterWorld::agent(0));
      ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("flat.driveable_surface"), std::string::npos) << e.what();
    }
  }
  fs::remove(root / "maps/expansion/boston-seaport.json");
  const Rasterizer r(tables, RasterOptions{});
  try {
    r.render(RasterWorld::agent(1));
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("boston-seaport.json"), std::string::npos) << e.what();
  }
  fs::remove_all(root);
}

}  // namespace
