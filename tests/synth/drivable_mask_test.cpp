#include "covernet/synth/detail/drivable_mask.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"

namespace covernet::synth {
namespace {

using geometry::Vec2;

std::uint8_t at(const raster::GrayImage& m, int row, int col) {
  return m.gray[static_cast<std::size_t>(row) * static_cast<std::size_t>(m.cols) + static_cast<std::size_t>(col)];
}

// A 4 m x 3 m map at 1 m/px holding one square from (1, 0.5) to (3, 2.5): pixel centres
// x = col + 0.5, y = 3 - row - 0.5. Inside: x in {1.5, 2.5}, y in {0.5 (edge: in), 1.5};
// y = 2.5 lies on the top edge, which the half-open rule leaves out.
TEST(DrivableMask, HandCountedSquare) {
  RoadMap map;
  map.width_m = 4.0;
  map.height_m = 3.0;
  map.drivable = {{{1.0, 0.5}, {3.0, 0.5}, {3.0, 2.5}, {1.0, 2.5}}};
  const raster::GrayImage m = drivable_mask(map, 1.0);
  ASSERT_EQ(m.rows, 3);
  ASSERT_EQ(m.cols, 4);
  const std::uint8_t expected[3][4] = {{0, 0, 0, 0}, {0, 255, 255, 0}, {0, 255, 255, 0}};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) EXPECT_EQ(at(m, r, c), expected[r][c]) << "row " << r << " col " << c;
  }
}

// A triangle (0,0), (10,0), (0,10) at 1 m/px on a 10 x 10 map: centre (c + 0.5, 9.5 - r)
// is inside when x + y < 10, i.e. c + 0.5 + 9.5 - r < 10, c < r: row r has r pixels on.
// Two overlapping copies fill the union once (255, not a sum).
TEST(DrivableMask, TriangleRowsAndUnion) {
  RoadMap map;
  map.width_m = map.height_m = 10.0;
  const Polygon triangle = {{0.0, 0.0}, {10.0, 0.0}, {0.0, 10.0}};
  map.drivable = {triangle, triangle};
  const raster::GrayImage m = drivable_mask(map, 1.0);
  for (int r = 0; r < 10; ++r) {
    int on = 0;
    for (int c = 0; c < 10; ++c) {
      const std::uint8_t v = at(m, r, c);
      ASSERT_TRUE(v == 0 || v == 255);
      on += v == 255;
      EXPECT_EQ(v == 255, c < r) << "row " << r << " col " << c;
    }
    EXPECT_EQ(on, r);
  }
}

// On a generated world the mask is RoadMap::on_drivable at every pixel centre: the scanline
// fill and the point test agree everywhere, edges included.
TEST(DrivableMask, EqualsOnDrivableAtEveryPixelCentre) {
  const RoadMap map = build_road_map({}, 2, "m");
  const double res = 0.5;
  const raster::GrayImage m = drivable_mask(map, res);
  ASSERT_EQ(m.cols, static_cast<int>(std::ceil(map.width_m / res)));
  ASSERT_EQ(m.rows, static_cast<int>(std::ceil(map.height_m / res)));
  std::size_t on = 0, disagree = 0;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      const Vec2 centre{(c + 0.5) * res, (m.rows - r - 0.5) * res};
      const bool drivable = map.on_drivable(centre);
      disagree += drivable != (at(m, r, c) == 255);
      on += drivable;
    }
  }
  EXPECT_EQ(disagree, 0u);
  EXPECT_GT(on, m.gray.size() / 20);  // a real road network, not an empty mask
  EXPECT_LT(on, m.gray.size());
}

TEST(DrivableMask, WritesAGreyPngThatReadsBack) {
  const RoadMap map = build_road_map({}, 2, "m");
  const auto dir = covernet::testing::temp_dir("synth_mask");
  write_drivable_mask_png(map, dir / "mask.png", 1.0);
  const raster::GrayImage back = raster::read_png_gray(dir / "mask.png");
  const raster::GrayImage drawn = drivable_mask(map, 1.0);
  EXPECT_EQ(back.rows, drawn.rows);
  EXPECT_EQ(back.cols, drawn.cols);
  EXPECT_EQ(back.gray, drawn.gray);
  EXPECT_THROW(drivable_mask(map, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace covernet::synth
