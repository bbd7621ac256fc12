#include "covernet/viz/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "../support/pictures.hpp"
#include "../support/test_paths.hpp"
#include "png_check.hpp"

namespace covernet::viz {
namespace {

namespace fs = std::filesystem;

TEST(LinePlot, WritesAPngWithAxesSeriesAndLegend) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  const std::vector<LineSeries> series = {
      {"fixed", {1, 2, 3, 4, 5, 8}, {2900, 1200, 640, 400, 270, 110}, std::nullopt, true, false},
      {"hybrid", {1, 2, 3, 4, 5, 8}, {2500, 900, 420, 260, 170, 70}, std::nullopt, true, false}};
  LinePlotOptions options;
  options.title = "Elements for 100% coverage";
  options.x_label = "epsilon (m)";
  options.y_label = "trajectories";
  const Canvas canvas = draw_line_plot(series, options);
  EXPECT_EQ(canvas.width(), 800);
  EXPECT_EQ(canvas.height(), 560);
  const fs::path dir = covernet::testing::temp_dir("viz_plot");
  canvas.save_png(dir / "p.png");
  const testing::PngSummary png = testing::read_png_summary((dir / "p.png").string());
  ASSERT_TRUE(png.decoded);
  EXPECT_EQ(png.width, 800);
  EXPECT_EQ(png.height, 560);
  EXPECT_GT(png.distinct_colors, 50u);
  EXPECT_GT(png.non_background_fraction, 0.01);
  EXPECT_LT(png.non_background_fraction, 0.5);
  // Both series' colours appear: palette 0 (blue) and 1 (orange) somewhere.
  bool blue = false, orange = false;
  for (int y = 0; y < canvas.height(); y += 1) {
    for (int x = 0; x < canvas.width(); x += 1) {
      const Color c = canvas.pixel(x, y);
      blue |= std::abs(c.r - palette(0).r) < 0.02 && std::abs(c.b - palette(0).b) < 0.02;
      orange |= std::abs(c.r - palette(1).r) < 0.02 && std::abs(c.g - palette(1).g) < 0.02 &&
                std::abs(c.b - palette(1).b) < 0.02;
    }
  }
  EXPECT_TRUE(blue);
  EXPECT_TRUE(orange);
  fs::remove_all(dir);
}

TEST(LinePlot, RefusesBadInput) {
  LinePlotOptions options;
  EXPECT_THROW(draw_line_plot({{"a", {1, 2}, {1}, std::nullopt, true, false}}, options), std::invalid_argument);
  EXPECT_THROW(draw_line_plot({{"a", {NAN}, {1}, std::nullopt, true, false}}, options), std::invalid_argument);
  options.legend_at = "middle";
  EXPECT_NE(options.validate(), "");
}

}  // namespace
}  // namespace covernet::viz
