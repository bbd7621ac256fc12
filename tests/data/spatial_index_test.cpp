#include "covernet/data/nuscenes/spatial_index.hpp"

#include <gtest/gtest.h>

#include <random>

namespace covernet::data::nuscenes {
namespace {

TEST(GridIndex, EqualsABruteForceScan) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-500, 500), size(0, 80);
  std::vector<Box> boxes;
  for (int i = 0; i < 2000; ++i) {
    const double x = pos(rng), y = pos(rng);
    boxes.push_back({x, y, x + size(rng), y + size(rng)});
  }
  boxes.push_back({-2000, -2000, 2000, 2000});  // one huge element spanning every cell
  boxes.push_back(Box::empty());                // never returned
  const GridIndex grid(boxes, 20.0);
  for (int q = 0; q < 200; ++q) {
    const double x = pos(rng) * 1.5, y = pos(rng) * 1.5;
    const Box query{x, y, x + size(rng), y + size(rng)};
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < boxes.size(); ++i) {
      if (!boxes[i].is_empty() && boxes[i].overlaps(query)) expected.push_back(i);
    }
    ASSERT_EQ(grid.query(query), expected) << q;
  }
  EXPECT_EQ(grid.query({5000, 5000, 5001, 5001}), std::vector<std::uint32_t>{});
}

TEST(GridIndex, TouchingBoxesOverlapAndEmptyIndexAnswersNothing) {
  const GridIndex grid({{0, 0, 1, 1}}, 10.0);
  EXPECT_EQ(grid.query({1, 1, 2, 2}), std::vector<std::uint32_t>{0});
  EXPECT_TRUE(GridIndex({}, 10.0).query({0, 0, 1, 1}).empty());
  EXPECT_TRUE(Box::empty().is_empty());
  EXPECT_TRUE(Box::around({1, 2}, 3, 4).contains({4, 6}));
}

}  // namespace
}  // namespace covernet::data::nuscenes
