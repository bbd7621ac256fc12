#include "covernet/trajset/trajectory_set.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

TEST(TrajectorySet, HoldsKTimesTTimesTwoFloats) {
  const TrajectorySet set(2, 3, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11});
  EXPECT_EQ(set.size(), 2u);
  EXPECT_EQ(set.horizon(), 3u);
  EXPECT_EQ(set.stride(), 6u);
  EXPECT_EQ(set.trajectory(1)[0], 6.0f);
  EXPECT_EQ(set.trajectory(1)[5], 11.0f);
  EXPECT_THROW(TrajectorySet(2, 3, {0, 1, 2}), InputError);
}

TEST(TrajectorySet, SubsetKeepsTheOrderAsked) {
  const TrajectorySet set(3, 1, {0, 0, 1, 1, 2, 2});
  const std::vector<std::size_t> pick = {2, 0, 2};
  const TrajectorySet sub = set.subset(pick);
  EXPECT_EQ(sub.values(), (std::vector<float>{2, 2, 0, 0, 2, 2}));
  const std::vector<std::size_t> bad = {3};
  EXPECT_THROW(set.subset(bad), std::out_of_range);
}

TEST(TrajectorySet, CheckFiniteNamesTheRecord) {
  TrajectorySet ok(1, 2, {0, 1, 2, 3});
  EXPECT_NO_THROW(ok.check_finite("f.npy"));
  const TrajectorySet bad(2, 2, {0, 1, 2, 3, 4, 5, NAN, 7});
  try {
    bad.check_finite("f.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "f.npy: trajectory 1, point 1, x is NaN");
  }
  const TrajectorySet inf(1, 1, {0, INFINITY});
  EXPECT_THROW(inf.check_finite("g"), InputError);
}

}  // namespace
}  // namespace covernet::trajset
