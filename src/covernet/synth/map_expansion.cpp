#include "covernet/synth/detail/map_expansion.hpp"

#include <cmath>
#include <map>
#include <string>

#include "covernet/synth/detail/token.hpp"

namespace covernet::synth {

using geometry::Vec2;
using nlohmann::ordered_json;

std::string lane_token(std::uint64_t token_seed, std::size_t index) {
  return make_token(token_seed, "map:lane", index);
}

namespace {

class ExpansionBuilder {
 public:
  explicit ExpansionBuilder(std::uint64_t seed) : seed_(seed) {}

  std::string token(const char* layer) { return make_token(seed_, layer, counters_[layer]++); }

  std::string node(Vec2 p) {
    std::string t = token("map:node");
    nodes_.push_back(ordered_json{{"token", t}, {"x", p.x}, {"y", p.y}});
    return t;
  }
  std::string polygon(const Polygon& exterior) {
    ordered_json record;
    std::string t = token("map:polygon");
    record["token"] = t;
    ordered_json node_tokens = ordered_json::array();
    for (const Vec2& p : exterior) node_tokens.push_back(node(p));
    record["exterior_node_tokens"] = std::move(node_tokens);
    record["holes"] = ordered_json::array();
    polygons_.push_back(std::move(record));
    return t;
  }
  std::string line(const std::vector<Vec2>& points) {
    std::string t = token("map:line");
    ordered_json node_tokens = ordered_json::array();
    for (const Vec2& p : points) node_tokens.push_back(node(p));
    lines_.push_back(ordered_json{{"token", t}, {"node_tokens", std::move(node_tokens)}});
    return t;
  }

  ordered_json nodes_ = ordered_json::array(), lines_ = ordered_json::array(),
               polygons_ = ordered_json::array();

 private:
  std::uint64_t seed_;
  std::map<std::string, std::uint64_t> counters_;
};

}  // namespace

ordered_json map_expansion_json(const RoadMap& map, std::uint64_t token_seed) {
  ExpansionBuilder b(token_seed);
  const ordered_json empty = ordered_json::array();

  ordered_json drivable_polygons = ordered_json::array();
  for (const Polygon& p : map.drivable) drivable_polygons.push_back(b.polygon(p));
  ordered_json drivable_area = ordered_json::array();
  drivable_area.push_back({{"token", b.token("map:drivable_area")}, {"polygon_tokens", drivable_polygons}});

  ordered_json lanes = ordered_json::array(), connectors = ordered_json::array();
  ordered_json arclines = ordered_json::object(), connectivity = ordered_json::object();
  for (std::size_t i = 0; i < map.lanes.size(); ++i) {
    const MapLane& lane = map.lanes[i];
    const std::string t = lane_token(token_seed, i);
    const std::string polygon = b.polygon(buffer_path(lane.path, 0.5 * map.lane_width_m, 2.0));
    if (lane.kind == LaneKind::kConnector) {
      connectors.push_back({{"token", t}, {"polygon_token", polygon}});
    } else {
      // The edge lines cross the lane at its start and end.
      auto edge = [&](const geometry::Pose2& pose) {
        const Vec2 left{-std::sin(pose.yaw_rad), std::cos(pose.yaw_rad)};
        const double h = 0.5 * map.lane_width_m;
        return b.line({pose.position - h * left, pose.position + h * left});
      };
      ordered_json record;
      record["token"] = t;
      record["polygon_token"] = polygon;
      record["lane_type"] = "CAR";
      record["from_edge_line_token"] = edge(lane.path.start());
      record["to_edge_line_token"] = edge(lane.path.end());
      record["left_lane_divider_segments"] = empty;
      record["right_lane_divider_segments"] = empty;
      lanes.push_back(std::move(record));
    }
    arclines[t] = arcline_records(lane.path);
    ordered_json incoming = ordered_json::array(), outgoing = ordered_json::array();
    for (const int j : lane.incoming) incoming.push_back(lane_token(token_seed, static_cast<std::size_t>(j)));
    for (const int j : lane.outgoing) outgoing.push_back(lane_token(token_seed, static_cast<std::size_t>(j)));
    connectivity[t] = {{"incoming", incoming}, {"outgoing", outgoing}};
  }

  ordered_json crossings = ordered_json::array(), walkways = ordered_json::array();
  for (const Crosswalk& c : map.crosswalks)
    crossings.push_back({{"token", b.token("map:ped_crossing")}, {"polygon_token", b.polygon(c.polygon)},
                         {"road_segment_token", nullptr}});
  for (const Walkway& w : map.walkways)
    walkways.push_back({{"token", b.token("map:walkway")}, {"polygon_token", b.polygon(w.polygon)}});
  ordered_json road_dividers = ordered_json::array(), lane_dividers = ordered_json::array();
  for (const auto& line : map.road_dividers)
    road_dividers.push_back({{"token", b.token("map:road_divider")}, {"line_token", b.line(line)},
                             {"road_segment_token", nullptr}});
  for (const auto& line : map.lane_dividers)
    lane_dividers.push_back({{"token", b.token("map:lane_divider")}, {"line_token", b.line(line)},
                             {"lane_divider_segments", empty}});

  ordered_json out;
  out["polygon"] = std::move(b.polygons_);
  out["line"] = std::move(b.lines_);
  out["node"] = std::move(b.nodes_);
  out["drivable_area"] = std::move(drivable_area);
  out["road_segment"] = empty;
  out["road_block"] = empty;
  out["lane"] = std::move(lanes);
  out["ped_crossing"] = std::move(crossings);
  out["walkway"] = std::move(walkways);
  out["stop_line"] = empty;
  out["carpark_area"] = empty;
  out["road_divider"] = std::move(road_dividers);
  out["lane_divider"] = std::move(lane_dividers);
  out["traffic_light"] = empty;
  out["lane_connector"] = std::move(connectors);
  out["version"] = "1.3";
  out["canvas_edge"] = {map.width_m, map.height_m};
  out["arcline_path_3"] = std::move(arclines);
  out["connectivity"] = std::move(connectivity);
  return out;
}

}  // namespace covernet::synth
