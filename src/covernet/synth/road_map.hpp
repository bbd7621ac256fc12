#pragma once
// A synthetic road network: a grid of blocks whose interior nodes are 4-way or T
// intersections (with straight, left and right lane connectors) and whose corner nodes
// are bends of varied radius. Two-way roads with 1 or 2 lanes per direction (right-hand
// traffic), optional parking strips, walkways on both sides, crosswalks on every arm of
// every intersection. Global frame: metres, yaw counter-clockwise from +x; every
// coordinate is positive (the devkit's map masks need it).

#include <cstdint>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"
#include "covernet/synth/path.hpp"

namespace covernet::synth {

using Polygon = std::vector<geometry::Vec2>;  // counter-clockwise, first point not repeated

enum class LaneKind { kRoad, kConnector, kBend };  // kConnector: inside an intersection
enum class Turn { kNone, kStraight, kLeft, kRight };

struct MapLane {
  LaneKind kind = LaneKind::kRoad;
  Turn turn = Turn::kNone;  // connectors and bends
  Path path;
  int road = -1;            // road lanes: the road; -1 otherwise
  int direction = 0;        // road lanes: 0 along the road's axis, 1 against it
  int lane_index = 0;       // 0 next to the road's axis (innermost), n-1 outermost
  int node = -1;            // connectors/bends: their node; road lanes: the node they end at
  std::vector<int> incoming, outgoing;         // lane indices (connectivity)
  int left_neighbour = -1, right_neighbour = -1;  // parallel road lane, same direction
  double speed_limit_mps = 0.0;
};

struct MapNode {
  geometry::Vec2 center;
  unsigned arms = 0;     // bit a set: an arm towards direction a (0 E, 1 N, 2 W, 3 S)
  bool bend = false;     // two arms: the roads meet in a curve of radius half_m
  double half_m = 0.0;   // intersections: half the box side; bends: curve radius
};

struct Road {
  int from_node = -1, to_node = -1;
  int arm = 0;                       // direction from from_node to to_node
  geometry::Vec2 start, end;         // axis, at the two nodes' edges
  double half_width_m = 0.0;         // drivable half width (lanes, shoulder, parking)
  bool parking = false;
};

struct Walkway {
  Polygon polygon;
  int road = -1;
  int side = 1;                      // +1 left of the road axis, -1 right
  geometry::Vec2 from_end, to_end;   // centerline ends near road.from_node / road.to_node
};

struct Crosswalk {
  Polygon polygon;
  int node = -1, arm = 0, road = -1;
  // Where the crossing meets the walkways: on the left (+1) and right (-1) side walkways.
  geometry::Vec2 left_point, right_point;
};

struct RoadMap {
  std::string name;
  double width_m = 0.0, height_m = 0.0;  // canvas_edge
  int lanes_per_direction = 1;
  double lane_width_m = 3.5;
  std::vector<MapNode> nodes;
  std::vector<Road> roads;
  std::vector<MapLane> lanes;
  std::vector<Polygon> drivable;        // overlapping pieces; the drivable area is their union
  std::vector<Walkway> walkways;
  std::vector<Crosswalk> crosswalks;
  std::vector<std::vector<geometry::Vec2>> road_dividers, lane_dividers;
  std::vector<geometry::Pose2> parking_spots;  // parked-car poses (on the drivable area)

  bool on_drivable(geometry::Vec2 p) const;
  // Crosswalk at (node, arm), or -1.
  int crosswalk_at(int node, int arm) const;
};

struct MapOptions {
  int min_grid_nodes = 3, max_grid_nodes = 4;        // nodes per grid row/column
  double min_block_m = 95.0, max_block_m = 140.0;    // node spacing
  double lane_width_m = 3.5;
  double two_lane_probability = 0.6;                 // per map: 2 lanes per direction
  double parking_probability = 0.4;                  // per road
  double min_bend_radius_m = 14.0, max_bend_radius_m = 40.0;
  // Empty when valid, else "field = value must be ...".
  std::string validate() const;
};

RoadMap build_road_map(const MapOptions& options, std::uint64_t seed, std::string name);

// Geometry helpers shared with the tests.
double signed_area(const Polygon& polygon);
bool point_in_polygon(const Polygon& polygon, geometry::Vec2 p);
bool polygon_self_intersects(const Polygon& polygon);

}  // namespace covernet::synth
