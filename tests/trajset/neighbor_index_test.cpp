#include "covernet/trajset/detail/neighbor_index.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "covernet/trajset/distance.hpp"
#include "test_sets.hpp"

namespace covernet::trajset::detail {
namespace {

std::vector<std::uint32_t> brute_force(const TrajectorySet& set, std::size_t i, double eps) {
  std::vector<std::uint32_t> out;
  for (std::size_t j = 0; j < set.size(); ++j) {
    if (within(trajectory_distance(set.trajectory(i), set.trajectory(j), Metric::kMax), eps)) {
      out.push_back(static_cast<std::uint32_t>(j));
    }
  }
  return out;
}

std::vector<std::uint32_t> indexed(const NeighborIndex& index, std::size_t i) {
  std::vector<std::uint32_t> out;
  index.for_each_neighbor(i, [&](std::uint32_t j) { out.push_back(j); });
  std::sort(out.begin(), out.end());
  return out;
}

TEST(NeighborIndex, EqualsBruteForceOnSampledFutures) {
  const TrajectorySet set = testing::sampled(1500, 7);
  for (double eps : {0.5, 2.0, 8.0}) {
    const NeighborIndex index(set, eps);
    for (std::size_t i = 0; i < set.size(); i += 7) {
      ASSERT_EQ(indexed(index, i), brute_force(set, i, eps)) << "eps " << eps << " i " << i;
    }
  }
}

TEST(NeighborIndex, HandlesDuplicatesAndIdenticalKeys) {
  // 100 copies of the same trajectory and one other: the tree cannot split the copies.
  std::vector<float> xy;
  for (int k = 0; k < 100; ++k) xy.insert(xy.end(), {0, 1, 0, 2});
  xy.insert(xy.end(), {0, 1, 0, 5});
  const TrajectorySet set(101, 2, xy);
  const NeighborIndex index(set, 1.0);
  EXPECT_EQ(indexed(index, 0).size(), 100u);
  EXPECT_EQ(indexed(index, 100), std::vector<std::uint32_t>{100});
}

TEST(NeighborIndex, BoundaryIsInclusiveLikeTheReference) {
  // Exactly epsilon apart at one point: covered (<=), a float step further: not.
  const TrajectorySet set = testing::points_on_a_line({0.0f, 2.0f, std::nextafter(2.0f, 3.0f)});
  const NeighborIndex index(set, 2.0);
  EXPECT_EQ(indexed(index, 0), (std::vector<std::uint32_t>{0, 1}));
}

TEST(NeighborIndex, QueriesArbitraryTrajectories) {
  const TrajectorySet set = testing::points_on_a_line({0, 1, 2, 3, 10});
  const NeighborIndex index(set, 1.0);
  std::vector<std::uint32_t> hits;
  const std::vector<float> query = {2.5f, 0.0f};
  index.for_each_within(query, [&](std::uint32_t j) { hits.push_back(j); });
  std::sort(hits.begin(), hits.end());
  EXPECT_EQ(hits, (std::vector<std::uint32_t>{2, 3}));
}

TEST(NeighborIndex, EmptySetHasNoNeighbours) {
  const NeighborIndex index(TrajectorySet(0, 12, {}), 2.0);
  const std::vector<float> query(24, 0.0f);
  int calls = 0;
  index.for_each_within(query, [&](std::uint32_t) { ++calls; });
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace covernet::trajset::detail
