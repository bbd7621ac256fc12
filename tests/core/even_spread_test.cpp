#include "covernet/core/even_spread.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace covernet {
namespace {

TEST(EvenSpread, TakesItemFloorOfINOverMax) {
  // n = 10, max = 4: items 0, 2 (10/4 = 2.5), 5, 7 (30/4 = 7.5).
  EXPECT_EQ(even_spread(std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 4), (std::vector<int>{0, 2, 5, 7}));
  // n = 7, max = 3: 0, 2 (7/3), 4 (14/3).
  EXPECT_EQ(even_spread(std::vector<std::string>{"a", "b", "c", "d", "e", "f", "g"}, 3),
            (std::vector<std::string>{"a", "c", "e"}));
}

TEST(EvenSpread, KeepsEverythingWhenUncappedOrShort) {
  const std::vector<int> v{3, 1, 2};
  EXPECT_EQ(even_spread(v, 0), v);
  EXPECT_EQ(even_spread(v, 3), v);
  EXPECT_EQ(even_spread(v, 10), v);
  EXPECT_TRUE(even_spread(std::vector<int>{}, 2).empty());
}

TEST(EvenSpread, MovesMoveOnlyItems) {
  std::vector<std::unique_ptr<int>> v;
  for (int i = 0; i < 5; ++i) v.push_back(std::make_unique<int>(i));
  const auto out = even_spread(std::move(v), 2);  // items 0 and 2
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(*out[0], 0);
  EXPECT_EQ(*out[1], 2);
}

}  // namespace
}  // namespace covernet
