#include "covernet/synth/detail/overview_png.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include <set>

#include "../support/test_paths.hpp"

namespace covernet::synth {
namespace {

// Distinct colours and the share of non-background pixels of a PNG.
struct PngStats {
  int width = 0, height = 0;
  std::size_t colours = 0;
  double lit_fraction = 0.0;
};
PngStats stats(const std::filesystem::path& path) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  PngStats out;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    out.width = cairo_image_surface_get_width(s);
    out.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    const bool a8 = cairo_image_surface_get_format(s) == CAIRO_FORMAT_A8;
    std::set<std::uint32_t> colours;
    std::size_t lit = 0;
    auto pixel = [&](int x, int y) -> std::uint32_t {
      return a8 ? data[y * stride + x] : reinterpret_cast<const std::uint32_t*>(data + y * stride)[x] & 0xFFFFFF;
    };
    const std::uint32_t background = pixel(0, 0);  // the corner is outside the network
    for (int y = 0; y < out.height; ++y) {
      for (int x = 0; x < out.width; ++x) {
        const std::uint32_t v = pixel(x, y);
        colours.insert(v);
        lit += v != background;
      }
    }
    out.colours = colours.size();
    out.lit_fraction = static_cast<double>(lit) / (out.width * out.height);
  }
  cairo_surface_destroy(s);
  return out;
}

TEST(OverviewPng, ShowsMapAndTracks) {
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

TEST(DrivableMask, IsBinaryAndMatchesOnDrivable) {
  const RoadMap map = build_road_map({}, 2, "m");
  const auto dir = covernet::testing::temp_dir("synth_mask");
  write_drivable_mask_png(map, dir / "mask.png", 1.0);
  cairo_surface_t* s = cairo_image_surface_create_from_png((dir / "mask.png").c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  const int h = cairo_image_surface_get_height(s), stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  const bool a8 = cairo_image_surface_get_format(s) == CAIRO_FORMAT_A8;
  int agree = 0, total = 0;
  for (int row = 5; row < h; row += 7) {
    for (int col = 5; col < cairo_image_surface_get_width(s); col += 7) {
      // The devkit's MapMask convention: pixel centre (col + 0.5, h - row - 0.5) metres at 1 m/px.
      const geometry::Vec2 p{col + 0.5, h - row - 0.5};
      // A grayscale PNG reads back as RGB24 (gray in every channel).
      const unsigned v = a8 ? data[row * stride + col] : (reinterpret_cast<const std::uint32_t*>(data + row * stride)[col] & 0xFF);
      agree += (v > 127) == map.on_drivable(p);
      ++total;
    }
  }
  cairo_surface_destroy(s);
  EXPECT_GT(agree, 0.97 * total);  // edges differ by rasterisation only
}

}  // namespace
}  // namespace covernet::synth
