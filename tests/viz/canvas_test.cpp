#include "covernet/viz/canvas.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "../support/pictures.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "png_check.hpp"

namespace covernet::viz {
namespace {

namespace fs = std::filesystem;

TEST(WorldToPixel, MapsCornersAndFlipsY) {
  // World x in [0, 10], y in [0, 5] onto pixels [100, 300] x [50, 150] (top, bottom).
  const WorldToPixel t(0, 10, 0, 5, 100, 50, 300, 150, false);
  EXPECT_DOUBLE_EQ(t(0, 0).x, 100);
  EXPECT_DOUBLE_EQ(t(0, 0).y, 150);  // world y_min at the bottom
  EXPECT_DOUBLE_EQ(t(10, 5).x, 300);
  EXPECT_DOUBLE_EQ(t(10, 5).y, 50);
  EXPECT_DOUBLE_EQ(t(5, 2.5).x, 200);
  EXPECT_DOUBLE_EQ(t(5, 2.5).y, 100);
  // Equal aspect: 20 px/m on both axes; x grows to [-5, 15] around its centre.
  const WorldToPixel e(0, 10, 0, 5, 100, 50, 500, 150, true);
  EXPECT_DOUBLE_EQ(e.px_per_unit_x(), 20);
  EXPECT_DOUBLE_EQ(e.px_per_unit_y(), 20);
  EXPECT_DOUBLE_EQ(e.x_min(), -5);
  EXPECT_DOUBLE_EQ(e.x_max(), 15);
  EXPECT_DOUBLE_EQ(e(5, 2.5).x, 300);
  EXPECT_THROW(WorldToPixel(1, 1, 0, 1, 0, 0, 10, 10, false), std::invalid_argument);
}

TEST(Ticks, NiceValuesAndLabels) {
  EXPECT_EQ(nice_ticks(0, 10, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(nice_ticks(1, 8, 8), (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(nice_ticks(0, 3000, 6), (std::vector<double>{0, 500, 1000, 1500, 2000, 2500, 3000}));
  EXPECT_EQ(nice_ticks(-1.2, 1.2, 4), (std::vector<double>{-1, 0, 1}));  // raw step 0.6 -> 1
  EXPECT_EQ(nice_ticks(-1.2, 1.2, 6), (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
  EXPECT_EQ(tick_label(0.5), "0.5");
  EXPECT_EQ(tick_label(2.0), "2");
  EXPECT_EQ(tick_label(-0.0), "0");
  EXPECT_EQ(tick_label(2500), "2500");
}

TEST(Canvas, DrawsWhereAskedAndSavesAReadablePng) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  Canvas canvas(120, 80);
  EXPECT_EQ(canvas.pixel(5, 5).r, 1.0);  // white background
  canvas.rectangle({10, 10}, 20, 20, colors::kBlue);
  const Color inside = canvas.pixel(20, 20);
  EXPECT_NEAR(inside.b, colors::kBlue.b, 0.01);
  EXPECT_NEAR(inside.r, colors::kBlue.r, 0.01);
  const Point line[2] = {{0, 60}, {119, 60}};
  canvas.polyline(line, {colors::kRed, 3.0});
  EXPECT_NEAR(canvas.pixel(60, 60).r, colors::kRed.r, 0.01);
  EXPECT_NEAR(canvas.pixel(60, 60).g, colors::kRed.g, 0.01);
  canvas.text({60, 40}, "covernet", colors::kBlack, 14, Anchor::kCenter, Baseline::kMiddle);
  EXPECT_GT(canvas.text_width("covernet", 14), 30.0);

  const fs::path dir = covernet::testing::temp_dir("viz_canvas");
  canvas.save_png(dir / "c.png");
  const testing::PngSummary png = testing::read_png_summary((dir / "c.png").string());
  ASSERT_TRUE(png.decoded);
  EXPECT_EQ(png.width, 120);
  EXPECT_EQ(png.height, 80);
  EXPECT_GT(png.distinct_colors, 10u);  // text is anti-aliased
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename(), "c.png");  // no temporary left
  }
  EXPECT_THROW(canvas.save_png(dir / "no" / "such" / "c.png"), InputError);
  fs::remove_all(dir);
}

TEST(Canvas, FillsAPolygonByItsCentres) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  Canvas canvas(40, 40);
  // A right triangle with legs of 30 px along the top and left edges from (5, 5).
  const Point triangle[3] = {{5, 5}, {35, 5}, {5, 35}};
  canvas.polygon(triangle, colors::kBlue);
  EXPECT_NEAR(canvas.pixel(10, 10).b, colors::kBlue.b, 0.01);  // well inside
  EXPECT_NEAR(canvas.pixel(10, 10).r, colors::kBlue.r, 0.01);
  EXPECT_EQ(canvas.pixel(30, 30).r, 1.0);  // beyond the hypotenuse x + y = 40: white
  EXPECT_EQ(canvas.pixel(2, 2).r, 1.0);    // outside the legs
  const Point two[2] = {{0, 0}, {39, 39}};
  canvas.polygon(two, colors::kRed);  // fewer than 3 points: nothing
  EXPECT_EQ(canvas.pixel(20, 20).r, 1.0);
}

// What a build without cairo does instead of drawing, and that a build with it draws.
TEST(Canvas, WithoutCairoRefusesAndSaysWhy) {
  if (pictures_available()) {
    EXPECT_EQ(Canvas(4, 3).width(), 4);
    return;
  }
  try {
    Canvas canvas(4, 3);
    FAIL() << "a build without cairo made a Canvas";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no cairo"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("libcairo2-dev"), std::string::npos) << e.what();
  }
}

TEST(Canvas, RefusesSillySizes) {
  EXPECT_THROW(Canvas(0, 10), std::invalid_argument);
  EXPECT_THROW(Canvas(10, 20000), std::invalid_argument);
}

}  // namespace
}  // namespace covernet::viz
