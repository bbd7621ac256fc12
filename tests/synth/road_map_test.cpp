#include "covernet/core/error.hpp"
#include "covernet/synth/road_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace covernet::synth {
namespace {

using geometry::Vec2;

std::vector<RoadMap> some_maps() {
  std::vector<RoadMap> maps;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) maps.push_back(build_road_map(MapOptions{}, seed, "m"));
  return maps;
}

TEST(PolygonHelpers, DetectBowTieAndArea) {
  EXPECT_TRUE(polygon_self_intersects({{0, 0}, {2, 2}, {2, 0}, {0, 2}}));
  EXPECT_FALSE(polygon_self_intersects({{0, 0}, {2, 0}, {2, 2}, {0, 2}}));
  EXPECT_TRUE(polygon_self_intersects({{0, 0}, {2, 0}, {2, 0}, {0, 2}}));  // repeated vertex
  EXPECT_DOUBLE_EQ(signed_area({{0, 0}, {2, 0}, {2, 2}, {0, 2}}), 4.0);
  EXPECT_TRUE(point_in_polygon({{0, 0}, {2, 0}, {2, 2}, {0, 2}}, {1, 1}));
  EXPECT_FALSE(point_in_polygon({{0, 0}, {2, 0}, {2, 2}, {0, 2}}, {3, 1}));
}

TEST(MapOptions, ValidateNamesTheField) {
  MapOptions o;
  EXPECT_EQ(o.validate(), "");
  o.min_grid_nodes = 1;
  EXPECT_NE(o.validate().find("min_grid_nodes"), std::string::npos);
  o = {};
  o.min_block_m = 50;
  EXPECT_NE(o.validate().find("min_block_m"), std::string::npos);
  EXPECT_THROW(build_road_map(o, 1, "m"), InputError);
}

TEST(RoadMap, EveryPolygonIsValid) {
  for (const RoadMap& map : some_maps()) {
    std::vector<const Polygon*> all;
    for (const Polygon& p : map.drivable) all.push_back(&p);
    for (const Walkway& w : map.walkways) all.push_back(&w.polygon);
    for (const Crosswalk& c : map.crosswalks) all.push_back(&c.polygon);
    ASSERT_FALSE(all.empty());
    for (const Polygon* p : all) {
      ASSERT_GE(p->size(), 3u);
      EXPECT_GT(signed_area(*p), 1.0);  // counter-clockwise, positive area
      EXPECT_FALSE(polygon_self_intersects(*p));
      for (const Vec2& v : *p) {
        EXPECT_GT(v.x, 0.0);
        EXPECT_GT(v.y, 0.0);
        EXPECT_LT(v.x, map.width_m);
        EXPECT_LT(v.y, map.height_m);
      }
    }
  }
}

TEST(RoadMap, LanesAreConnectedContinuouslyAndLieOnTheDrivableArea) {
  for (const RoadMap& map : some_maps()) {
    for (std::size_t i = 0; i < map.lanes.size(); ++i) {
      const MapLane& lane = map.lanes[i];
      ASSERT_FALSE(lane.outgoing.empty()) << "lane " << i << " is a dead end";
      ASSERT_FALSE(lane.incoming.empty()) << "lane " << i << " is unreachable";
      for (const int j : lane.outgoing) {
        const auto a = lane.path.end(), b = map.lanes[j].path.start();
        EXPECT_LT((a.position - b.position).norm(), 1e-9);
        EXPECT_NEAR(geometry::wrap_angle(a.yaw_rad - b.yaw_rad), 0.0, 1e-9);
        const auto& back = map.lanes[j].incoming;
        EXPECT_NE(std::find(back.begin(), back.end(), static_cast<int>(i)), back.end());
      }
      for (const Vec2& p : lane.path.sample(0.5)) EXPECT_TRUE(map.on_drivable(p)) << "lane " << i;
    }
  }
}

TEST(RoadMap, IntersectionsOfferStraightLeftAndRightAndBendsVaryInRadius) {
  std::set<int> lane_counts;
  std::set<long> radii;
  for (const RoadMap& map : some_maps()) {
    lane_counts.insert(map.lanes_per_direction);
    std::set<Turn> turns;
    for (const MapLane& lane : map.lanes) {
      if (lane.kind == LaneKind::kConnector) turns.insert(lane.turn);
      if (lane.kind == LaneKind::kBend) {
        for (const PathPiece& p : lane.path.pieces())
          if (p.curvature_per_m != 0.0) radii.insert(std::lround(1.0 / std::abs(p.curvature_per_m)));
      }
    }
    EXPECT_EQ(turns, (std::set<Turn>{Turn::kStraight, Turn::kLeft, Turn::kRight}));
    // A road lane that reaches a 4-way intersection forks into several futures.
    std::size_t max_fork = 0;
    for (const MapLane& lane : map.lanes)
      if (lane.kind == LaneKind::kRoad) max_fork = std::max(max_fork, lane.outgoing.size());
    EXPECT_GE(max_fork, map.lanes_per_direction == 1 ? 3u : 2u);
    EXPECT_FALSE(map.crosswalks.empty());
    EXPECT_EQ(map.walkways.size(), 2 * map.roads.size());
  }
  EXPECT_EQ(lane_counts, (std::set<int>{1, 2}));  // single- and multi-lane roads across maps
  EXPECT_GE(radii.size(), 8u);
}

TEST(RoadMap, WalkwaysAndCrosswalkEndsAreWhereTheyClaim) {
  for (const RoadMap& map : some_maps()) {
    for (const Walkway& w : map.walkways) {
      EXPECT_TRUE(point_in_polygon(w.polygon, 0.5 * (w.from_end + w.to_end)));
      EXPECT_FALSE(map.on_drivable(0.5 * (w.from_end + w.to_end)));
    }
    for (const Crosswalk& c : map.crosswalks) {
      const Walkway& left = map.walkways[static_cast<std::size_t>(2 * c.road)];
      const Walkway& right = map.walkways[static_cast<std::size_t>(2 * c.road + 1)];
      EXPECT_TRUE(point_in_polygon(left.polygon, c.left_point));
      EXPECT_TRUE(point_in_polygon(right.polygon, c.right_point));
      EXPECT_TRUE(point_in_polygon(c.polygon, 0.5 * (c.left_point + c.right_point)));
    }
  }
}

TEST(RoadMap, SameSeedSameMapOtherSeedOtherMap) {
  const RoadMap a = build_road_map({}, 5, "m"), b = build_road_map({}, 5, "m"), c = build_road_map({}, 6, "m");
  ASSERT_EQ(a.lanes.size(), b.lanes.size());
  for (std::size_t i = 0; i < a.lanes.size(); ++i) EXPECT_EQ(a.lanes[i].path.end().position, b.lanes[i].path.end().position);
  EXPECT_FALSE(a.width_m == c.width_m && a.height_m == c.height_m);
}

}  // namespace
}  // namespace covernet::synth
