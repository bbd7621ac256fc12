#include "covernet/trajset/refine_to_means.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

// Trajectories of one point (x, 0) each, for hand-worked cases along a line.
TrajectorySet on_x_axis(const std::vector<float>& xs) {
  std::vector<float> xy;
  for (float x : xs) xy.insert(xy.end(), {x, 0.0f});
  return TrajectorySet(xs.size(), 1, xy);
}

TEST(RefineToMeans, EachElementMovesToTheMeanOfTheCandidatesNearestToItWithinEpsilon) {
  // Two points per trajectory. Around element 0: a mean of (0, 0), (1/3, 1); around
  // element 1: (10.5, 0), (11, 0); element 2 has no candidate and stays; the last
  // candidate is beyond epsilon = 3 of every element and moves nothing.
  const TrajectorySet set(3, 2, {0, 0, 0, 0, /**/ 10, 0, 10, 0, /**/ 100, 100, 100, 100});
  const TrajectorySet candidates(6, 2,
                                 {0, 0, 0, 0, /**/ 1, 0, 1, 1, /**/ -1, 0, 0, 2,  // near element 0
                                  10, 0, 10, 0, /**/ 11, 0, 12, 0,               // near element 1
                                  50, 50, 50, 50});                              // near none
  const TrajectorySet refined = refine_to_means(set, candidates, 3.0, 1);
  ASSERT_EQ(refined.size(), 3u);
  ASSERT_EQ(refined.horizon(), 2u);
  const std::vector<float> expected = {0, 0, 1.0f / 3.0f, 1, /**/ 10.5f, 0, 11, 0, /**/ 100, 100, 100, 100};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_FLOAT_EQ(refined.values()[i], expected[i]) << i;
}

TEST(RefineToMeans, AssignmentsAreRecomputedAfterEveryIteration) {
  // Worked by hand, epsilon 4.5. Iteration 1: 0 and 1.9 go to element 0 (at 0), 2.1 and
  // 8 to element 1 (at 4): elements 0.95 and 5.05. Iteration 2: 2.1 is now nearer
  // element 0 (1.15 against 2.95): elements (0 + 1.9 + 2.1) / 3 and 8.
  const TrajectorySet set = on_x_axis({0, 4});
  const TrajectorySet candidates = on_x_axis({0, 1.9f, 2.1f, 8});
  const TrajectorySet one = refine_to_means(set, candidates, 4.5, 1);
  EXPECT_NEAR(one.values()[0], 0.95, 1e-6);
  EXPECT_NEAR(one.values()[2], 5.05, 1e-6);
  const TrajectorySet two = refine_to_means(set, candidates, 4.5, 2);
  EXPECT_NEAR(two.values()[0], 4.0 / 3.0, 1e-6);
  EXPECT_NEAR(two.values()[2], 8.0, 1e-6);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(two.values()[2 * i + 1], 0.0f) << "y stays 0";
}

TEST(RefineToMeans, ATieGoesToTheLowerIndexAndZeroIterationsChangeNothing) {
  const TrajectorySet set = on_x_axis({0, 2});
  const TrajectorySet candidates = on_x_axis({1});  // 1 m from both
  const TrajectorySet refined = refine_to_means(set, candidates, 1.0, 1);
  EXPECT_EQ(refined.values()[0], 1.0f) << "element 0 takes the tie";
  EXPECT_EQ(refined.values()[2], 2.0f) << "element 1 had no candidate";
  EXPECT_EQ(refine_to_means(set, candidates, 1.0, 0).values(), set.values());
  EXPECT_EQ(refine_to_means(set, TrajectorySet(0, 1, {}), 1.0, 3).values(), set.values()) << "no candidates";
}

TEST(RefineToMeans, RefusesWhatItCannotRefine) {
  const TrajectorySet set = on_x_axis({0});
  const TrajectorySet two_points(1, 2, {0, 0, 0, 1});
  EXPECT_THROW(refine_to_means(set, two_points, 1.0, 1), InputError);
  EXPECT_THROW(refine_to_means(TrajectorySet(0, 1, {}), set, 1.0, 1), InputError);
  for (double eps : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(refine_to_means(set, set, eps, 1), InputError) << eps;
  }
}

}  // namespace
}  // namespace covernet::trajset
