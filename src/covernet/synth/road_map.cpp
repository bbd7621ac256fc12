#include "covernet/core/error.hpp"
#include "covernet/synth/road_map.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "covernet/core/random.hpp"

namespace covernet::synth {

using geometry::Pose2;
using geometry::Vec2;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMargin_m = 40.0;          // canvas border around the network
constexpr double kShoulder_m = 0.5;         // drivable beyond the outermost lane
constexpr double kParkingWidth_m = 2.5;
constexpr double kWalkwayWidth_m = 3.0;
constexpr double kCrosswalkWidth_m = 3.0;
constexpr double kBoxExtra_m = 6.5;         // intersection half side beyond the lanes
constexpr double kConnectorSpeed_mps = 9.0; // drivers slow down inside intersections
constexpr double kRoadSpeed_mps = 15.0;

// Exact unit vectors of the four arm directions (no cos(pi/2) noise).
constexpr std::array<Vec2, 4> kArmDir = {Vec2{1, 0}, Vec2{0, 1}, Vec2{-1, 0}, Vec2{0, -1}};
constexpr std::array<double, 4> kArmYaw = {0.0, kPi / 2, kPi, -kPi / 2};

double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
Vec2 right_of(double yaw) { return {std::sin(yaw), -std::cos(yaw)}; }
Vec2 left_of(double yaw) { return {-std::sin(yaw), std::cos(yaw)}; }
int opposite(int arm) { return (arm + 2) % 4; }

Polygon ccw(Polygon p) {
  if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
  return p;
}

// Rectangle along a segment, lateral range [lo, hi] (positive = left), CCW.
Polygon strip(Vec2 a, Vec2 b, double lo, double hi) {
  const Vec2 d = b - a;
  const double len = d.norm();
  const Vec2 left{-d.y / len, d.x / len};
  return ccw({a + lo * left, b + lo * left, b + hi * left, a + hi * left});
}

// A connector from pose `from` to pose `to` for a quarter turn or straight crossing:
// straight, arc of radius min(forward, lateral), straight. Exact for axis-aligned roads.
Path quarter_turn(const Pose2& from, const Pose2& to, Turn turn) {
  const Vec2 d = to.position - from.position;
  const double yaw = from.yaw_rad;
  const double fx = dot(d, {std::cos(yaw), std::sin(yaw)});
  const double fy = dot(d, left_of(yaw));
  if (turn == Turn::kStraight) {
    if (std::abs(fy) > 1e-6 || !(fx > 0)) throw std::logic_error("quarter_turn: straight connector not aligned");
    return Path::chain(from, {{0.0, fx}});
  }
  const double side = turn == Turn::kLeft ? 1.0 : -1.0;
  const double lateral = side * fy;
  if (!(fx > 0) || !(lateral > 0)) throw std::logic_error("quarter_turn: end not ahead and to the turn side");
  const double r = std::min(fx, lateral);
  return Path::chain(from, {{0.0, fx - r}, {side / r, r * kPi / 2}, {0.0, lateral - r}});
}

}  // namespace

double signed_area(const Polygon& polygon) {
  double a = 0.0;
  for (std::size_t i = 0, n = polygon.size(); i < n; ++i) {
    const Vec2 p = polygon[i], q = polygon[(i + 1) % n];
    a += p.x * q.y - q.x * p.y;
  }
  return 0.5 * a;
}

bool point_in_polygon(const Polygon& polygon, Vec2 p) {
  bool inside = false;
  for (std::size_t i = 0, n = polygon.size(), j = n - 1; i < n; j = i++) {
    const Vec2 a = polygon[i], b = polygon[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) inside = !inside;
  }
  return inside;
}

bool polygon_self_intersects(const Polygon& polygon) {
  const std::size_t n = polygon.size();
  auto orient = [](Vec2 a, Vec2 b, Vec2 c) {
    const double v = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    return (v > 1e-12) - (v < -1e-12);
  };
  auto on_segment = [](Vec2 a, Vec2 b, Vec2 p) {
    return std::min(a.x, b.x) - 1e-12 <= p.x && p.x <= std::max(a.x, b.x) + 1e-12 &&
           std::min(a.y, b.y) - 1e-12 <= p.y && p.y <= std::max(a.y, b.y) + 1e-12;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = polygon[i], b = polygon[(i + 1) % n];
    if (a == b) return true;  // repeated vertex: a degenerate edge
    for (std::size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // neighbouring edges share a vertex
      const Vec2 c = polygon[j], d = polygon[(j + 1) % n];
      const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
      if (o1 != o2 && o3 != o4) return true;
      if ((o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) ||
          (o3 == 0 && on_segment(c, d, a)) || (o4 == 0 && on_segment(c, d, b))) return true;
    }
  }
  return false;
}

bool RoadMap::on_drivable(Vec2 p) const {
  for (const Polygon& polygon : drivable) {
    if (point_in_polygon(polygon, p)) return true;
  }
  return false;
}

int RoadMap::crosswalk_at(int node, int arm) const {
  for (std::size_t i = 0; i < crosswalks.size(); ++i) {
    if (crosswalks[i].node == node && crosswalks[i].arm == arm) return static_cast<int>(i);
  }
  return -1;
}

std::string MapOptions::validate() const {
  if (min_grid_nodes < 2) return "min_grid_nodes = " + std::to_string(min_grid_nodes) + " must be >= 2";
  if (max_grid_nodes < min_grid_nodes || max_grid_nodes > 8)
    return "max_grid_nodes = " + std::to_string(max_grid_nodes) + " must be in [min_grid_nodes, 8]";
  if (!(lane_width_m >= 2.5 && lane_width_m <= 5.0)) return "lane_width_m = " + std::to_string(lane_width_m) + " must be in [2.5, 5]";
  if (!(min_bend_radius_m >= 2 * lane_width_m + kBoxExtra_m) || !(max_bend_radius_m >= min_bend_radius_m))
    return "min_bend_radius_m = " + std::to_string(min_bend_radius_m) +
           " must be >= 2 lanes + 6.5 m and <= max_bend_radius_m";
  // A block holds two node extents and a road of >= 20 m. Bends are the grid's corners:
  // two of them share a block only on a 2-node-wide grid.
  const double other_end = min_grid_nodes == 2 ? max_bend_radius_m : 2 * lane_width_m + kBoxExtra_m;
  if (!(min_block_m >= max_bend_radius_m + other_end + 20.0) || !(max_block_m >= min_block_m))
    return "min_block_m = " + std::to_string(min_block_m) +
           " must be >= max_bend_radius_m + the other node's extent + 20 m and <= max_block_m";
  for (const double p : {two_lane_probability, parking_probability}) {
    if (!(p >= 0.0 && p <= 1.0)) return "probabilities must be in [0, 1], got " + std::to_string(p);
  }
  return {};
}

RoadMap build_road_map(const MapOptions& options, std::uint64_t seed, std::string name) {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw InputError("MapOptions." + problem);
  }
  Random rng(seed);
  RoadMap map;
  map.name = std::move(name);
  map.lane_width_m = options.lane_width_m;
  const double w = options.lane_width_m;
  const int n_lanes = rng.chance(options.two_lane_probability) ? 2 : 1;
  map.lanes_per_direction = n_lanes;
  const int nx = rng.integer(options.min_grid_nodes, options.max_grid_nodes);
  const int ny = rng.integer(options.min_grid_nodes, options.max_grid_nodes);
  std::vector<double> xs{kMargin_m}, ys{kMargin_m};
  for (int i = 1; i < nx; ++i) xs.push_back(xs.back() + rng.uniform(options.min_block_m, options.max_block_m));
  for (int j = 1; j < ny; ++j) ys.push_back(ys.back() + rng.uniform(options.min_block_m, options.max_block_m));
  map.width_m = xs.back() + kMargin_m;
  map.height_m = ys.back() + kMargin_m;

  // Nodes.
  auto node_id = [nx](int i, int j) { return j * nx + i; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      MapNode node;
      node.center = {xs[i], ys[j]};
      if (i + 1 < nx) node.arms |= 1u << 0;
      if (j + 1 < ny) node.arms |= 1u << 1;
      if (i > 0) node.arms |= 1u << 2;
      if (j > 0) node.arms |= 1u << 3;
      node.bend = std::popcount(node.arms) == 2;
      node.half_m = node.bend ? rng.uniform(options.min_bend_radius_m, options.max_bend_radius_m)
                              : n_lanes * w + kBoxExtra_m;
      map.nodes.push_back(node);
    }
  }

  // Roads (east and north arms of every node) and their lanes.
  // in_lane[node][arm][k]: the road lane arriving at node through arm; out_lane: leaving.
  const std::size_t n_nodes = map.nodes.size();
  std::vector<std::array<std::array<int, 2>, 4>> in_lane(n_nodes), out_lane(n_nodes);
  for (auto* table : {&in_lane, &out_lane})
    for (auto& arms : *table)
      for (auto& ks : arms) ks = {-1, -1};
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      for (const int arm : {0, 1}) {
        if (!(map.nodes[node_id(i, j)].arms & (1u << arm))) continue;
        Road road;
        road.from_node = node_id(i, j);
        road.to_node = arm == 0 ? node_id(i + 1, j) : node_id(i, j + 1);
        road.arm = arm;
        const MapNode& a = map.nodes[road.from_node];
        const MapNode& b = map.nodes[road.to_node];
        road.start = a.center + a.half_m * kArmDir[arm];
        road.end = b.center - b.half_m * kArmDir[arm];
        road.parking = rng.chance(options.parking_probability);
        road.half_width_m = n_lanes * w + kShoulder_m + (road.parking ? kParkingWidth_m : 0.0);
        const int road_index = static_cast<int>(map.roads.size());
        map.roads.push_back(road);
        const double length = (road.end - road.start).norm();
        for (int direction = 0; direction < 2; ++direction) {
          const double yaw = geometry::wrap_angle(kArmYaw[arm] + (direction ? kPi : 0.0));
          const Vec2 origin = direction ? road.end : road.start;
          const int end_node = direction ? road.from_node : road.to_node;
          const int start_node = direction ? road.to_node : road.from_node;
          const int end_arm = direction ? arm : opposite(arm);
          const int start_arm = direction ? opposite(arm) : arm;
          for (int k = 0; k < n_lanes; ++k) {
            MapLane lane;
            lane.kind = LaneKind::kRoad;
            lane.path = Path::chain({origin + ((k + 0.5) * w) * right_of(yaw), yaw}, {{0.0, length}});
            lane.road = road_index;
            lane.direction = direction;
            lane.lane_index = k;
            lane.node = end_node;
            lane.speed_limit_mps = kRoadSpeed_mps;
            const int id = static_cast<int>(map.lanes.size());
            in_lane[end_node][end_arm][k] = id;
            out_lane[start_node][start_arm][k] = id;
            if (k > 0) {
              lane.left_neighbour = id - 1;
              map.lanes[id - 1].right_neighbour = id;
            }
            map.lanes.push_back(std::move(lane));
          }
        }
        // Dividers: the axis between the two directions, and between same-direction lanes.
        map.road_dividers.push_back({road.start, road.end});
        if (n_lanes == 2) {
          const Vec2 left = left_of(kArmYaw[arm]);
          map.lane_dividers.push_back({road.start + w * left, road.end + w * left});
          map.lane_dividers.push_back({road.start - w * left, road.end - w * left});
        }
        // Drivable strip (0.5 m into the nodes so that the pieces overlap).
        const Vec2 ext = 0.5 * kArmDir[arm];
        map.drivable.push_back(strip(road.start - ext, road.end + ext, -road.half_width_m, road.half_width_m));
        // Walkways on both sides.
        for (const int side : {1, -1}) {
          Walkway walk;
          walk.road = road_index;
          walk.side = side;
          const double lo = road.half_width_m, hi = road.half_width_m + kWalkwayWidth_m;
          walk.polygon = side > 0 ? strip(road.start, road.end, lo, hi) : strip(road.start, road.end, -hi, -lo);
          const Vec2 offset = (side * (road.half_width_m + 0.5 * kWalkwayWidth_m)) * left_of(kArmYaw[arm]);
          walk.from_end = road.start + offset;
          walk.to_end = road.end + offset;
          map.walkways.push_back(std::move(walk));
        }
        // Parking spots along both kerbs, facing the traffic of their side.
        if (road.parking) {
          const double lateral = n_lanes * w + kShoulder_m + 0.5 * kParkingWidth_m;
          for (double s = 6.0; s + 6.0 < length; s += 6.5) {
            const Vec2 along = road.start + s * kArmDir[arm];
            map.parking_spots.push_back({along + lateral * right_of(kArmYaw[arm]), kArmYaw[arm]});
            map.parking_spots.push_back({along - lateral * right_of(kArmYaw[arm]),
                                         geometry::wrap_angle(kArmYaw[arm] + kPi)});
          }
        }
      }
    }
  }

  // Connectors (intersections) and curves (bends).
  for (std::size_t n = 0; n < n_nodes; ++n) {
    const MapNode& node = map.nodes[n];
    for (int ain = 0; ain < 4; ++ain) {
      if (!(node.arms & (1u << ain))) continue;
      for (int aout = 0; aout < 4; ++aout) {
        if (aout == ain || !(node.arms & (1u << aout))) continue;
        const int rel = ((aout - opposite(ain)) % 4 + 4) % 4;  // 0 straight, 1 left, 3 right
        const Turn turn = rel == 0 ? Turn::kStraight : rel == 1 ? Turn::kLeft : Turn::kRight;
        for (int k = 0; k < n_lanes; ++k) {
          // Intersections: left turns from the innermost lane, right turns from the
          // outermost, straight from every lane. Bends: every lane follows its curve.
          if (!node.bend && turn == Turn::kLeft && k != 0) continue;
          if (!node.bend && turn == Turn::kRight && k != n_lanes - 1) continue;
          const int from = in_lane[n][ain][k], to = out_lane[n][aout][k];
          MapLane lane;
          lane.kind = node.bend ? LaneKind::kBend : LaneKind::kConnector;
          lane.turn = turn;
          lane.path = quarter_turn(map.lanes[from].path.end(), map.lanes[to].path.start(), turn);
          lane.node = static_cast<int>(n);
          lane.lane_index = k;
          lane.speed_limit_mps = node.bend ? kRoadSpeed_mps : kConnectorSpeed_mps;
          lane.incoming = {from};
          lane.outgoing = {to};
          const int id = static_cast<int>(map.lanes.size());
          map.lanes[from].outgoing.push_back(id);
          map.lanes[to].incoming.push_back(id);
          map.lanes.push_back(std::move(lane));
        }
      }
    }
    if (node.bend) {
      // The curve's drivable area: an annulus quarter around the curve's centre.
      int a1 = -1, a2 = -1;
      for (int a = 0; a < 4; ++a) {
        if (node.arms & (1u << a)) (a1 < 0 ? a1 : a2) = a;
      }
      double half_width = 0.0;
      for (const Road& road : map.roads) {
        if (road.from_node == static_cast<int>(n) || road.to_node == static_cast<int>(n))
          half_width = std::max(half_width, road.half_width_m);
      }
      const double r = node.half_m;
      const Vec2 centre = node.center + r * kArmDir[a1] + r * kArmDir[a2];
      const Vec2 p1 = node.center + r * kArmDir[a1] - centre, p2 = node.center + r * kArmDir[a2] - centre;
      const double t1 = std::atan2(p1.y, p1.x);
      const double sweep = geometry::wrap_angle(std::atan2(p2.y, p2.x) - t1);
      constexpr int kSteps = 24;
      Polygon sector;
      for (int i = 0; i <= kSteps; ++i) {
        const double t = t1 + sweep * i / kSteps;
        sector.push_back(centre + (r + half_width) * Vec2{std::cos(t), std::sin(t)});
      }
      for (int i = kSteps; i >= 0; --i) {
        const double t = t1 + sweep * i / kSteps;
        sector.push_back(centre + (r - half_width) * Vec2{std::cos(t), std::sin(t)});
      }
      map.drivable.push_back(ccw(std::move(sector)));
    } else {
      const double h = node.half_m;
      const Vec2 c = node.center;
      map.drivable.push_back({c + Vec2{-h, -h}, c + Vec2{h, -h}, c + Vec2{h, h}, c + Vec2{-h, h}});
      // A crosswalk on every arm, just outside the box.
      for (int arm = 0; arm < 4; ++arm) {
        if (!(node.arms & (1u << arm))) continue;
        int road_index = -1;
        for (std::size_t r = 0; r < map.roads.size(); ++r) {
          const Road& road = map.roads[r];
          if ((road.from_node == static_cast<int>(n) && road.arm == arm) ||
              (road.to_node == static_cast<int>(n) && opposite(road.arm) == arm))
            road_index = static_cast<int>(r);
        }
        const Road& road = map.roads[road_index];
        Crosswalk cw;
        cw.node = static_cast<int>(n);
        cw.arm = arm;
        cw.road = road_index;
        const Vec2 a = c + (h + 0.5) * kArmDir[arm], b = c + (h + 0.5 + kCrosswalkWidth_m) * kArmDir[arm];
        cw.polygon = strip(a, b, -road.half_width_m, road.half_width_m);
        const Vec2 mid = c + (h + 0.5 + 0.5 * kCrosswalkWidth_m) * kArmDir[arm];
        // "Left" and "right" in the road's own axis frame, to match Walkway::side.
        const Vec2 left = left_of(kArmYaw[road.arm]);
        const double lateral = road.half_width_m + 0.5 * kWalkwayWidth_m;
        cw.left_point = mid + lateral * left;
        cw.right_point = mid - lateral * left;
        map.crosswalks.push_back(std::move(cw));
      }
    }
  }
  return map;
}

}  // namespace covernet::synth
