#include "covernet/synth/detail/overview_png.hpp"

#include <gtest/gtest.h>

#include <set>

#include "../support/pictures.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/raster/png.hpp"

namespace covernet::synth {
namespace {

// Distinct colours and the share of non-background pixels of a PNG.
struct PngStats {
  int width = 0, height = 0;
  std::size_t colours = 0;
  double lit_fraction = 0.0;
};
PngStats stats(const std::filesystem::path& path) {
  const raster::Image image = raster::read_png(path);
  PngStats out;
  out.width = image.cols;
  out.height = image.rows;
  auto pixel = [&](int x, int y) -> std::uint32_t {
    const std::uint8_t* p = image.rgb.data() + 3 * (static_cast<std::size_t>(y) * image.cols + x);
    return static_cast<std::uint32_t>(p[0]) << 16 | static_cast<std::uint32_t>(p[1]) << 8 | p[2];
  };
  const std::uint32_t background = pixel(0, 0);  // the corner is outside the network
  std::set<std::uint32_t> colours;
  std::size_t lit = 0;
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      const std::uint32_t v = pixel(x, y);
      colours.insert(v);
      lit += v != background;
    }
  }
  out.colours = colours.size();
  out.lit_fraction = static_cast<double>(lit) / (out.width * out.height);
  return out;
}

TEST(OverviewPng, ShowsMapAndTracks) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  const RoadMap map = build_road_map({}, 2, "m");
  const SceneTracks tracks = simulate_scene(map, {}, 3);
  const auto dir = covernet::testing::temp_dir("synth_png");
  write_overview_png(map, tracks, dir / "overview.png", 600);
  const PngStats s = stats(dir / "overview.png");
  EXPECT_EQ(std::max(s.width, s.height), 600);
  EXPECT_GE(s.colours, 6u);  // background, drivable, walkway, crosswalk, lanes, tracks, boxes
  EXPECT_GT(s.lit_fraction, 0.1);
  EXPECT_LT(s.lit_fraction, 0.95);
  EXPECT_FALSE(std::filesystem::exists(dir / "overview.png.tmp"));
}

// Without cairo the overview is refused with a message that says why, and nothing is written.
TEST(OverviewPng, WithoutCairoIsRefused) {
  if (viz::pictures_available()) GTEST_SKIP() << "this build has cairo (OverviewPng.ShowsMapAndTracks)";
  const RoadMap map = build_road_map({}, 2, "m");
  const SceneTracks tracks = simulate_scene(map, {}, 3);
  const auto dir = covernet::testing::temp_dir("synth_png_none");
  EXPECT_THROW(write_overview_png(map, tracks, dir / "overview.png", 600), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "overview.png"));
}

}  // namespace
}  // namespace covernet::synth
