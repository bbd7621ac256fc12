#pragma once
// A tiny synthetic dataroot for raster tests, with positions chosen so that every
// expected pixel can be worked out by hand (the design's mapping: agent-frame point
// (x right, y forward) at row = 400 - y / 0.1, col = 250 + x / 0.1).
//
// Tables: tests/data/tiny_dataroot.hpp's world (a car, the target, at (0,0) yaw 0 in
// sample 0; (5,0) yaw 0.1; (11,1) yaw 0.3; ...) on map "boston-seaport", plus three
// agents in sample 0 only: a truck at (20, 10), a pedestrian at (10, -10), a barrier
// at (5, 15). With the target heading +x (east), "ahead" is +x and "right" is -y.
//
// Map (global metres):
//   drivable_area  x 10..20, y -5..5             -> rows 200..300, cols 200..300
//   ped_crossing   x 14..16, y -5..5, with a hole x 14.5..15.5, y -1..1
//                                                 -> rows 240..260 (hole rows 245..255, cols 240..260)
//   walkway        x -8..-6, y -20..20           -> rows 460..480, cols 50..450
//   lane A         along +x at y = 0, x 25..35   -> col 250, rows 150..50, heading = the agent's
//   lane B         along +y at x = 30, y -15..15 -> row 100, cols 400..100, heading +90 degrees

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../data/tiny_dataroot.hpp"

namespace covernet::testing {

inline nlohmann::json raster_tiny_map() {
  using nlohmann::json;
  json nodes = json::array(), polygons = json::array();
  int n = 0;
  auto rect = [&](const std::string& token, double x0, double y0, double x1, double y1, json holes = json::array()) {
    json ids = json::array();
    for (auto [x, y] : {std::pair{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}) {
      std::string id = std::to_string(n++);
      id.insert(id.begin(), 'n');
      nodes.push_back({{"token", id}, {"x", x}, {"y", y}});
      ids.push_back(id);
    }
    polygons.push_back({{"token", token}, {"exterior_node_tokens", ids}, {"holes", holes}});
    return ids;
  };
  rect("p-drivable", 10, -5, 20, 5);
  // The hole's nodes first (as a throwaway polygon's) so that they exist.
  const json hole_ids = rect("p-hole-nodes", 14.5, -1, 15.5, 1);
  polygons.erase(polygons.size() - 1);
  rect("p-ped", 14, -5, 16, 5, json::array({{{"node_tokens", hole_ids}}}));
  rect("p-walk", -8, -20, -6, 20);
  rect("p-lane-a", 25, -1, 35, 1);
  rect("p-lane-b", 29, -15, 31, 15);
  json m = {{"version", "1.3"}, {"canvas_edge", {200.0, 200.0}}, {"node", nodes}, {"polygon", polygons},
            {"line", json::array()}};
  for (const char* layer : {"road_segment", "road_block", "stop_line", "carpark_area", "lane_connector",
                            "traffic_light", "road_divider", "lane_divider"}) {
    m[layer] = json::array();
  }
  m["drivable_area"] = json::array({{{"token", "da"}, {"polygon_tokens", {"p-drivable"}}}});
  m["ped_crossing"] = json::array({{{"token", "pc"}, {"polygon_token", "p-ped"}}});
  m["walkway"] = json::array({{{"token", "ww"}, {"polygon_token", "p-walk"}}});
  m["lane"] = json::array({{{"token", "lane-a"}, {"polygon_token", "p-lane-a"}, {"lane_type", "CAR"}},
                           {{"token", "lane-b"}, {"polygon_token", "p-lane-b"}, {"lane_type", "CAR"}}});
  auto straight = [](double x0, double y0, double x1, double y1, double yaw) {
    const double length = std::hypot(x1 - x0, y1 - y0);
    return json::array({{{"start_pose", {x0, y0, yaw}}, {"end_pose", {x1, y1, yaw}}, {"shape", "LSR"},
                         {"radius", 999.0}, {"segment_length", {0.0, length, 0.0}}}});
  };
  m["arcline_path_3"] = {{"lane-a", straight(25, 0, 35, 0, 0.0)},
                         {"lane-b", straight(30, -15, 30, 15, std::acos(0.0))}};
  m["connectivity"] = json::object();
  return m;
}

struct RasterWorld : TinyWorld {
  // Extra agents of sample 0 (one annotation each).
  static std::string extra_instance(int i) { return tiny_token('d', 10 + i); }

  RasterWorld() {
    using nlohmann::json;
    const char* names[3] = {"vehicle.truck", "human.pedestrian.adult", "movable_object.barrier"};
    const double xy[3][2] = {{20, 10}, {10, -10}, {5, 15}};
    const double size[3][3] = {{2.5, 8.0, 3.0}, {0.8, 0.8, 1.8}, {0.5, 2.0, 1.0}};
    for (int i = 0; i < 3; ++i) {
      const std::string cat = tiny_token('a', 10 + i), ann = tiny_token('c', 10 + i);
      tables["category"].push_back({{"token", cat}, {"name", names[i]}, {"description", ""}});
      tables["instance"].push_back({{"token", extra_instance(i)}, {"category_token", cat}, {"nbr_annotations", 1},
                                    {"first_annotation_token", ann}, {"last_annotation_token", ann}});
      tables["sample_annotation"].push_back(
          {{"token", ann}, {"sample_token", sample(0)}, {"instance_token", extra_instance(i)},
           {"visibility_token", "4"}, {"attribute_tokens", json::array()},
           {"translation", {xy[i][0], xy[i][1], 0.5}}, {"size", {size[i][0], size[i][1], size[i][2]}},
           {"rotation", {1.0, 0.0, 0.0, 0.0}}, {"prev", ""}, {"next", ""}, {"num_lidar_pts", 1},
           {"num_radar_pts", 0}});
    }
  }

  // DIR/v1.0-tiny/*.json, DIR/maps/expansion/boston-seaport.json, and a prediction split
  // "val" (maps/prediction/{prediction_scenes,splits}.json) of the target in samples 0..2.
  void write_all(const std::filesystem::path& dataroot) const {
    write(dataroot);
    std::filesystem::create_directories(dataroot / "maps/expansion");
    std::filesystem::create_directories(dataroot / "maps/prediction");
    std::ofstream(dataroot / "maps/expansion/boston-seaport.json") << raster_tiny_map().dump();
    std::ofstream(dataroot / "maps/prediction/prediction_scenes.json")
        << nlohmann::json{{"scene-a", {agent(0), agent(1), agent(2)}}}.dump();
    std::ofstream(dataroot / "maps/prediction/splits.json") << nlohmann::json{{"val", {"scene-a"}}}.dump();
  }
};

}  // namespace covernet::testing
