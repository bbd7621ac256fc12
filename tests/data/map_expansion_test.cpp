#include "covernet/data/nuscenes/map_expansion.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A 10 m square (0..10) with a 4 m square hole (3..7), a lane on it, a divider line.
json tiny_map() {
  json nodes = json::array();
  const double xy[][2] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}, {3, 3}, {7, 3}, {7, 7}, {3, 7}, {20, 20}, {25, 20}};
  const char* names[] = {"n0", "n1", "n2", "n3", "n4", "n5", "n6", "n7", "n8", "n9"};
  for (int i = 0; i < 10; ++i) nodes.push_back({{"token", names[i]}, {"x", xy[i][0]}, {"y", xy[i][1]}});
  json m = {{"version", "1.3"}, {"canvas_edge", {100.0, 100.0}}, {"node", nodes}};
  m["polygon"] = json::array({{{"token", "p0"},
                               {"exterior_node_tokens", {"n0", "n1", "n2", "n3"}},
                               {"holes", json::array({{{"node_tokens", {"n4", "n5", "n6", "n7"}}},
                                                      {{"node_tokens", json::array()}}})}}});
  m["line"] = json::array({{{"token", "l0"}, {"node_tokens", {"n8", "n9"}}}, {{"token", "l1"}, {"node_tokens", json::array()}}});
  for (const char* layer : {"road_segment", "road_block", "ped_crossing", "walkway", "stop_line", "carpark_area",
                            "lane_connector", "traffic_light"}) {
    m[layer] = json::array();
  }
  m["drivable_area"] = json::array({{{"token", "da0"}, {"polygon_tokens", {"p0"}}}});
  m["lane"] = json::array({{{"token", "lane-0"}, {"polygon_token", "p0"}, {"lane_type", "CAR"}}});
  m["road_divider"] = json::array({{{"token", "rd0"}, {"line_token", "l0"}}});
  m["lane_divider"] = json::array({{{"token", "ld0"}, {"line_token", "l1"}}});
  m["arcline_path_3"] = {{"lane-0", json::array({{{"start_pose", {1.0, 1.0, 0.0}}, {"end_pose", {9.0, 1.0, 0.0}},
                                                 {"shape", "LSR"}, {"radius", 999.0},
                                                 {"segment_length", {0.0, 8.0, 0.0}}}})}};
  m["connectivity"] = {{"lane-0", {{"incoming", json::array()}, {"outgoing", {"lane-1"}}}}};
  return m;
}

class TinyMap : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = covernet::testing::temp_dir("data_map"); }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const json& m, const std::string& text = "") {
    const fs::path p = dir_ / "tiny.json";
    std::ofstream(p) << (text.empty() ? m.dump() : text);
    return p;
  }
  std::string error(const json& m, const std::string& text = "") {
    try {
      MapExpansion::load(write(m, text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(TinyMap, LoadsGeometryHolesLanesAndConnectivity) {
  const MapExpansion m = MapExpansion::load(write(tiny_map()));
  EXPECT_EQ(m.name(), "tiny");
  ASSERT_EQ(m.polygons().size(), 1u);
  EXPECT_EQ(m.polygons()[0].holes.size(), 1u);  // the empty hole is dropped, as the devkit
  EXPECT_EQ(m.elements(MapLayer::kDrivableArea).size(), 1u);
  EXPECT_EQ(*m.find(MapLayer::kLane, "lane-0"), 0u);
  EXPECT_EQ(m.lane_centerline("lane-0", 1.0).size(), 9u);
  EXPECT_TRUE(m.lane_centerline("lane-9", 1.0).empty());
  EXPECT_EQ(m.connectivity("lane-0")->outgoing, std::vector<std::string>{"lane-1"});
  const auto lanes = m.lanes_in_box({0, 0, 2, 2}, 0.5);
  ASSERT_EQ(lanes.size(), 1u);
  EXPECT_EQ(lanes[0].poses.size(), 17u);
  EXPECT_FALSE(lanes[0].is_connector);
}

TEST_F(TinyMap, BoxQueriesFollowTheDevkitsIntersectRule) {
  const MapExpansion m = MapExpansion::load(write(tiny_map()));
  const auto hits = [&](MapLayer layer, Box b) { return m.records_in_box(layer, b).size(); };
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {4, 4, 6, 6}), 0u);      // inside the hole
  EXPECT_EQ(m.records_in_box(MapLayer::kDrivableArea, {4, 4, 6, 6}, QueryMode::kBoundsOverlap).size(), 1u);
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {2, 4, 4, 6}), 1u);      // across the hole's edge
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {0.5, 0.5, 1, 1}), 1u);  // inside the area
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {-5, -5, 15, 15}), 1u);  // around it
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {10, 10, 12, 12}), 1u);  // touching a corner
  EXPECT_EQ(hits(MapLayer::kDrivableArea, {11, 0, 12, 12}), 0u);   // beside it
  // Lines: some node strictly inside the box.
  EXPECT_EQ(hits(MapLayer::kRoadDivider, {19, 19, 21, 21}), 1u);
  EXPECT_EQ(hits(MapLayer::kRoadDivider, {21, 19, 24, 21}), 0u);  // crosses the segment, no node inside
  EXPECT_EQ(hits(MapLayer::kRoadDivider, {20, 20, 21, 21}), 0u);  // node on the border
  EXPECT_EQ(hits(MapLayer::kLaneDivider, {-100, -100, 100, 100}), 0u);  // a line of no nodes
}

TEST_F(TinyMap, MalformedPolygonsAndMissingPiecesAreNamed) {
  const std::string file = (dir_ / "tiny.json").string();
  json m = tiny_map();
  m["polygon"][0]["exterior_node_tokens"] = {"n0", "n1"};
  EXPECT_EQ(error(m), file + ": polygon p0: exterior has 2 nodes; a polygon needs at least 3");
  m = tiny_map();
  m["polygon"][0]["exterior_node_tokens"][2] = "n99";
  EXPECT_EQ(error(m), file + ": polygon p0: node n99 is not in 'node'");
  m = tiny_map();
  m["polygon"][0]["holes"][0]["node_tokens"] = {"n4", "n5"};
  EXPECT_EQ(error(m), file + ": polygon p0: hole 0 has 2 nodes; a ring needs at least 3");
  m = tiny_map();
  m["lane"][0]["polygon_token"] = "p7";
  EXPECT_EQ(error(m), file + ": lane lane-0: polygon p7 is not in 'polygon'");
  m = tiny_map();
  m["node"][3]["x"] = "ten";
  EXPECT_EQ(error(m), file + ": node n3: x is not a number");
  m = tiny_map();
  m.erase("walkway");
  EXPECT_EQ(error(m), file + ": layer 'walkway' is missing (v1.3 has every layer; an empty one is [])");
  m = tiny_map();
  m["version"] = "1.0";
  EXPECT_EQ(error(m), file + ": map version 1.0 is outdated: v1.3 or later is required");
  m = tiny_map();
  m["arcline_path_3"]["lane-0"][0]["radius"] = 0.0;
  EXPECT_NE(error(m).find("arcline_path_3 lane-0 path 0: radius"), std::string::npos);
  const std::string text = tiny_map().dump();
  EXPECT_NE(error(json(), text.substr(0, text.size() - 40)).find(file + ": malformed JSON near byte"),
            std::string::npos);
  fs::remove(file);
  try {
    MapExpansion::load(dir_, "nowhere");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("maps/expansion/nowhere.json: no such file"), std::string::npos);
  }
}

TEST(PolygonIntersectsBox, Triangle) {
  MapPolygon t;
  t.exterior = {{0, 0}, {4, 0}, {0, 4}};
  t.bounds = {0, 0, 4, 4};
  EXPECT_TRUE(polygon_intersects_box(t, {1, 1, 1.5, 1.5}));
  EXPECT_FALSE(polygon_intersects_box(t, {3, 3, 4, 4}));  // in the bounds, beyond the hypotenuse
  EXPECT_TRUE(polygon_intersects_box(t, {2, 2, 4, 4}));   // the hypotenuse touches (2, 2)
}

TEST(RealMap, BoxQueriesAndLanesEqualTheDevkit) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/expansion/boston-seaport.json");
  // Devkit output on the real map (record tokens, centerline poses) is map data and is not
  // kept in the repository: make it locally with fixtures/make_map_reference.py.
  const std::filesystem::path fixture = COVERNET_SOURCE_DIR "/tests/data/fixtures/map_reference.json";
  if (!std::filesystem::exists(fixture)) {
    GTEST_SKIP() << "local fixture absent: " << fixture << " (map data; make it with make_map_reference.py)";
  }
  const json ref = json::parse(io::read_file(fixture));
  const MapExpansion m = MapExpansion::load(covernet::testing::shared_data() / "nuscenes-mini-real", "boston-seaport");
  EXPECT_EQ(m.version(), "1.3");
  for (const json& patch : ref.at("patches")) {
    const Box box{patch["box"][0], patch["box"][1], patch["box"][2], patch["box"][3]};
    for (const auto& [layer_name, tokens] : patch.at("records").items()) {
      const MapLayer layer = *parse_map_layer(layer_name);
      std::vector<std::string> ours;
      for (std::uint32_t i : m.records_in_box(layer, box)) ours.push_back(m.elements(layer)[i].token);
      EXPECT_EQ(ours, tokens.get<std::vector<std::string>>()) << layer_name << " in " << patch["box"];
    }
  }
  for (const json& q : ref.at("lanes_in_radius")) {
    const double r = q["radius"];
    const auto lanes = m.lanes_in_box(Box::around({q["x"], q["y"]}, r, r), 0.5);
    ASSERT_EQ(lanes.size(), q["lanes"].size());
    for (const LaneCenterline& lane : lanes) {
      const json& expected = q["lanes"].at(lane.token);
      ASSERT_EQ(lane.poses.size(), expected["n"].get<std::size_t>()) << lane.token;
      EXPECT_NEAR(lane.poses.front().position.x, expected["first"][0].get<double>(), 1e-9);
      EXPECT_NEAR(lane.poses.back().position.y, expected["last"][1].get<double>(), 1e-9);
      EXPECT_NEAR(lane.poses.back().yaw_rad, expected["last"][2].get<double>(), 1e-9);
    }
  }
  for (const auto& [token, poses] : ref.at("real_lanes").items()) {
    const auto ours = m.lane_centerline(token, 0.5);
    ASSERT_EQ(ours.size(), poses.size()) << token;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      EXPECT_NEAR(ours[i].position.x, poses[i][0].get<double>(), 1e-9);
      EXPECT_NEAR(ours[i].position.y, poses[i][1].get<double>(), 1e-9);
      EXPECT_NEAR(ours[i].yaw_rad, poses[i][2].get<double>(), 1e-9);
    }
  }
}

}  // namespace
}  // namespace covernet::data::nuscenes
