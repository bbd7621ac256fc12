#include "covernet/viz/trajset_picture.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "../support/pictures.hpp"
#include "../support/test_paths.hpp"
#include "png_check.hpp"

namespace covernet::viz {
namespace {

namespace fs = std::filesystem;

TEST(TrajectoryPicture, DrawsASetInTheAgentFrame) {
  COVERNET_SKIP_WITHOUT_PICTURES();
  // Three trajectories of 2 points: straight ahead, left, right.
  const trajset::TrajectorySet set(3, 2, {0, 5, 0, 10, -2, 5, -5, 9, 2, 5, 5, 9});
  TrajectoryPictureOptions options;
  options.title = "3 trajectories";
  const Canvas canvas = draw_trajectory_sets({{&set, "set", colors::kBlue, 3.0, 1.0, true}}, options);
  const fs::path dir = covernet::testing::temp_dir("viz_picture");
  canvas.save_png(dir / "s.png");
  const testing::PngSummary png = testing::read_png_summary((dir / "s.png").string());
  ASSERT_TRUE(png.decoded);
  EXPECT_EQ(png.width, 640);
  EXPECT_EQ(png.height, 720);
  EXPECT_GT(png.distinct_colors, 30u);
  EXPECT_GT(png.non_background_fraction, 0.01);
  // Forward is up: the straight trajectory's midpoint (0, 7.5) m is blue, and it lies
  // above the agent's marker on the page.
  const double font = 16.0;  // height 720 / 45
  const WorldToPixel to_px(-7.0, 7.0, -2.0, 12.0, 4.0 * font, 2.8 * font, 640 - 1.2 * font, 720 - 3.4 * font, true);
  const Point mid = to_px(0.0, 7.5);
  const Color c = canvas.pixel(static_cast<int>(mid.x), static_cast<int>(mid.y));
  EXPECT_GT(c.b, 0.6);
  EXPECT_LT(c.r, 0.3);
  EXPECT_LT(mid.y, to_px(0.0, 0.0).y);
  EXPECT_THROW(draw_trajectory_sets({}, options), std::invalid_argument);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::viz
