#include "covernet/core/error.hpp"
#include "covernet/synth/traffic.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "covernet/core/random.hpp"

namespace covernet::synth {

using geometry::Pose2;
using geometry::Vec2;

namespace {

constexpr double kSampleDt_s = 0.5;
constexpr double kInf = std::numeric_limits<double>::infinity();

double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
Vec2 heading(double yaw) { return {std::cos(yaw), std::sin(yaw)}; }

struct Vehicle {
  std::string category;
  double length = 4.5, width = 1.9, height = 1.6, wheelbase = 2.7;
  // Driver: desired speed, IDM parameters, comfortable lateral acceleration.
  double v0 = 12.0, a_max = 2.0, b_comf = 2.5, headway_s = 1.5, s0 = 2.5, a_lat = 2.2;
  // State (rear axle).
  Vec2 rear;
  double yaw = 0.0, v = 0.0, steer = 0.0;
  std::deque<int> route;  // route[0] is the lane the vehicle is on
  double s = 0.0;         // station of the rear axle along route[0], m
  double hold_until_s = -kInf;    // starts from rest: stays until this time
  double stop_time_s = kInf;      // a stop mid-road is wanted from this time on
  double stop_duration_s = 0.0;
  double stop_station = -1.0;     // along route[0] while stopping, else < 0
  double stopped_for_s = 0.0;
  bool wants_lane_change = false;
  bool full_stop = false;         // at the end of this road lane
  bool full_stop_done = false;
  Vec2 centre() const { return rear + (0.5 * wheelbase) * heading(yaw); }
};

struct Pedestrian {
  Vec2 p;
  double yaw = 0.0, speed = 1.3;
  int walkway = 0;
  bool to_end = true;       // walking towards Walkway::to_end
  std::deque<Vec2> waypoints;
  double pause_until_s = -kInf;
  double current_speed = 0.0;
};

class Simulation {
 public:
  Simulation(const RoadMap& map, const TrafficOptions& o, std::uint64_t seed)
      : map_(map), o_(o), rng_(seed) {}

  SceneTracks run();

 private:
  // Route geometry.
  void extend_route(Vehicle& v);
  Pose2 route_pose(const Vehicle& v, double ahead_m) const;
  void project(Vehicle& v);
  double curve_speed(const Vehicle& v) const;
  // Driver.
  double acceleration(std::size_t i, double t);
  void maybe_change_lane(Vehicle& v);
  void step_vehicle(std::size_t i, double t, double dt);
  bool spawn_vehicle(Vehicle& v);
  void spawn_pedestrian(Pedestrian& p);
  void plan_walk(Pedestrian& p);
  void step_pedestrian(Pedestrian& p, double t, double dt);

  const RoadMap& map_;
  const TrafficOptions& o_;
  Random rng_;
  std::vector<Vehicle> vehicles_;
  std::vector<Pedestrian> pedestrians_;
};

int choose_weighted(Random& rng, const std::vector<double>& w) {
  double total = 0.0;
  for (double x : w) total += x;
  double u = rng.uniform() * total;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (u < w[i]) return static_cast<int>(i);
    u -= w[i];
  }
  return static_cast<int>(w.size()) - 1;
}

void Simulation::extend_route(Vehicle& v) {
  double ahead = -v.s;
  for (const int l : v.route) ahead += map_.lanes[l].path.length_m();
  while (ahead < 150.0) {
    const MapLane& last = map_.lanes[v.route.back()];
    // Turn choice: straight twice as likely as each turn. This is where futures fork.
    std::vector<double> weights;
    for (const int next : last.outgoing) {
      const Turn t = map_.lanes[next].turn;
      weights.push_back(t == Turn::kStraight || t == Turn::kNone ? 2.0 : 1.0);
    }
    const int next = last.outgoing[choose_weighted(rng_, weights)];
    v.route.push_back(next);
    ahead += map_.lanes[next].path.length_m();
  }
}

Pose2 Simulation::route_pose(const Vehicle& v, double ahead_m) const {
  double s = v.s + ahead_m;
  for (const int l : v.route) {
    const Path& path = map_.lanes[l].path;
    if (s <= path.length_m()) return path.pose_at(std::max(0.0, s));
    s -= path.length_m();
  }
  return map_.lanes[v.route.back()].path.end();
}

// Moves the station to the foot of the perpendicular from the rear axle (a few Newton
// steps), passing to the next lanes of the route as needed.
void Simulation::project(Vehicle& v) {
  for (int iter = 0; iter < 3; ++iter) {
    const Path& path = map_.lanes[v.route.front()].path;
    const Pose2 p = path.pose_at(std::clamp(v.s, 0.0, path.length_m()));
    v.s = std::max(0.0, v.s + dot(v.rear - p.position, heading(p.yaw_rad)));
    while (v.s > map_.lanes[v.route.front()].path.length_m() && v.route.size() > 1) {
      v.s -= map_.lanes[v.route.front()].path.length_m();
      v.route.pop_front();
      const MapLane& entered = map_.lanes[v.route.front()];
      v.stop_station = -1.0;
      if (entered.kind == LaneKind::kRoad) {
        v.wants_lane_change = entered.left_neighbour >= 0 || entered.right_neighbour >= 0
                                  ? rng_.chance(o_.lane_change_probability) : false;
        v.full_stop = rng_.chance(o_.full_stop_probability);
        v.full_stop_done = false;
      }
    }
  }
  extend_route(v);
}

// The highest speed from which the driver can still slow comfortably to every curve's
// and every lane's speed limit ahead.
double Simulation::curve_speed(const Vehicle& v) const {
  double allowed = v.v0;
  double offset = -v.s;  // distance from the vehicle to the start of the lane
  const double horizon = v.v * v.v / (2.0 * v.b_comf) + 30.0;
  for (const int l : v.route) {
    const MapLane& lane = map_.lanes[l];
    if (offset > horizon) break;
    for (const PathPiece& piece : lane.path.pieces()) {
      double limit = lane.speed_limit_mps;
      if (piece.curvature_per_m != 0.0) limit = std::min(limit, std::sqrt(v.a_lat / std::abs(piece.curvature_per_m)));
      const double d = std::max(0.0, offset);
      if (offset + piece.length_m >= 0.0) allowed = std::min(allowed, std::sqrt(limit * limit + 2.0 * v.b_comf * d));
      offset += piece.length_m;
    }
  }
  return allowed;
}

double Simulation::acceleration(std::size_t i, double t) {
  Vehicle& v = vehicles_[i];
  const double v0 = std::max(0.5, curve_speed(v));
  double a_free = v.v <= v0 ? v.a_max * (1.0 - std::pow(v.v / v0, 4)) : -std::min(VehicleLimits::kMaxDecel_mps2, 2.0 * (v.v - v0));
  // Obstacles ahead: (bumper-to-bumper gap, speed).
  double worst = 0.0;  // the largest interaction term
  auto interact = [&](double gap, double speed) {
    gap = std::max(gap, 0.1);
    const double s_star = v.s0 + std::max(0.0, v.v * v.headway_s + v.v * (v.v - speed) / (2.0 * std::sqrt(v.a_max * v.b_comf)));
    worst = std::max(worst, v.a_max * (s_star / gap) * (s_star / gap));
  };
  const double front = 0.5 * v.wheelbase + 0.5 * v.length;  // rear axle to front bumper
  // Leaders along the route (the first three lanes of it).
  for (std::size_t j = 0; j < vehicles_.size(); ++j) {
    if (j == i) continue;
    const Vehicle& u = vehicles_[j];
    double offset = -v.s;
    for (std::size_t k = 0; k < std::min<std::size_t>(3, v.route.size()); ++k) {
      if (u.route.front() == v.route[k]) {
        const double d = offset + u.s;  // rear axle to rear axle along the route
        if (d > 0.0) interact(d - front - (0.5 * u.length - 0.5 * u.wheelbase), u.v);
        break;
      }
      offset += map_.lanes[v.route[k]].path.length_m();
    }
  }
  const MapLane& lane = map_.lanes[v.route.front()];
  const double to_end = lane.path.length_m() - v.s;
  // Stopping mid-road, then waiting.
  if (v.stop_station < 0 && t >= v.stop_time_s && lane.kind == LaneKind::kRoad) {
    const double need = v.v * v.v / (2.0 * v.b_comf) + 8.0;
    if (to_end > need + 15.0) {
      v.stop_station = v.s + need;
      v.stopped_for_s = 0.0;
      v.stop_time_s = kInf;
    }
  }
  if (v.stop_station >= 0) {
    if (v.stopped_for_s >= v.stop_duration_s) {
      v.stop_station = -1.0;
    } else {
      interact(v.stop_station - v.s - front + v.s0, 0.0);  // the stop point as a standing obstacle
    }
  }
  // Intersections: full stop before entering (some drivers), and yielding to vehicles
  // already inside that came from another road or direction.
  if (lane.kind == LaneKind::kRoad && v.route.size() > 1 &&
      map_.lanes[v.route[1]].kind == LaneKind::kConnector && to_end < 50.0) {
    const int node = map_.lanes[v.route[1]].node;
    const int my_road = lane.road * 2 + lane.direction;
    bool blocked = false;
    for (std::size_t j = 0; j < vehicles_.size() && !blocked; ++j) {
      const MapLane& other = map_.lanes[vehicles_[j].route.front()];
      if (j == i || other.kind != LaneKind::kConnector || other.node != node) continue;
      const MapLane& came_from = map_.lanes[other.incoming.front()];
      blocked = came_from.road * 2 + came_from.direction != my_road;
    }
    const bool can_stop = to_end - front > v.v * v.v / (2.0 * 4.0);
    if (v.full_stop && !v.full_stop_done) {
      if (v.v < 0.2 && to_end - front < 4.0) v.full_stop_done = true;
      else if (can_stop) interact(to_end - front + 0.5 * v.s0, 0.0);
    }
    if (blocked && can_stop) interact(to_end - front + 0.5 * v.s0, 0.0);
  }
  return std::clamp(a_free - worst, -VehicleLimits::kMaxDecel_mps2, v.a_max);
}

void Simulation::maybe_change_lane(Vehicle& v) {
  const MapLane& lane = map_.lanes[v.route.front()];
  if (!v.wants_lane_change || lane.kind != LaneKind::kRoad || v.stop_station >= 0) return;
  if (v.s < 8.0 || lane.path.length_m() - v.s < 35.0 + v.v || v.v < 2.0) return;
  const int target = lane.left_neighbour >= 0 ? lane.left_neighbour : lane.right_neighbour;
  for (const Vehicle& u : vehicles_) {
    if (u.route.front() == target && u.s > v.s - 12.0 && u.s < v.s + 15.0) return;  // no gap yet
  }
  // Same road, parallel lanes of equal length: the station carries over.
  v.route.clear();
  v.route.push_back(target);
  v.wants_lane_change = false;
  extend_route(v);
}

void Simulation::step_vehicle(std::size_t i, double t, double dt) {
  Vehicle& v = vehicles_[i];
  if (t < v.hold_until_s) return;  // waiting to start from rest
  maybe_change_lane(v);
  const double a = acceleration(i, t);
  // Pure pursuit on the rear axle: look ahead 4..12 m depending on speed.
  const double look = std::clamp(2.5 + 0.6 * v.v, 4.0, 12.0);
  const Pose2 target = route_pose(v, look);
  const Vec2 d = target.position - v.rear;
  const double alpha = geometry::wrap_angle(std::atan2(d.y, d.x) - v.yaw);
  const double dist = std::max(d.norm(), 1.0);
  double steer = std::atan2(2.0 * v.wheelbase * std::sin(alpha), dist);
  steer = std::clamp(steer, -VehicleLimits::kMaxSteer_rad, VehicleLimits::kMaxSteer_rad);
  const double max_change = VehicleLimits::kMaxSteerRate_radps * dt;
  v.steer += std::clamp(steer - v.steer, -max_change, max_change);
  // Kinematic bicycle model (rear axle reference), explicit Euler with the new speed
  // clamped at 0: a vehicle never reverses.
  const double speed = std::max(0.0, v.v + a * dt);
  const double mean_v = 0.5 * (v.v + speed);
  v.rear = v.rear + (mean_v * dt) * heading(v.yaw + 0.5 * mean_v * std::tan(v.steer) / v.wheelbase * dt);
  v.yaw = geometry::wrap_angle(v.yaw + mean_v * std::tan(v.steer) / v.wheelbase * dt);
  v.v = speed;
  if (v.stop_station >= 0 && v.v < 0.1) v.stopped_for_s += dt;
  project(v);
}

bool Simulation::spawn_vehicle(Vehicle& v) {
  std::vector<int> road_lanes;
  for (std::size_t l = 0; l < map_.lanes.size(); ++l) {
    if (map_.lanes[l].kind == LaneKind::kRoad) road_lanes.push_back(static_cast<int>(l));
  }
  for (int attempt = 0; attempt < 60; ++attempt) {
    const int lane = road_lanes[static_cast<std::size_t>(rng_.integer(0, static_cast<int>(road_lanes.size()) - 1))];
    const Path& path = map_.lanes[lane].path;
    if (path.length_m() < 25.0) continue;
    const double s = rng_.uniform(8.0, path.length_m() - 12.0);
    bool free = true;
    for (const Vehicle& u : vehicles_) {
      if (u.route.front() == lane && std::abs(u.s - s) < 16.0) free = false;
    }
    if (!free) continue;
    const Pose2 pose = path.pose_at(s);
    v.rear = pose.position;
    v.yaw = pose.yaw_rad;
    v.route = {lane};
    v.s = s;
    extend_route(v);
    return true;
  }
  return false;
}

void Simulation::plan_walk(Pedestrian& p) {
  // Walk to the end of the walkway; at an intersection maybe cross to the other side
  // and walk back along it, else turn round.
  const Walkway& w = map_.walkways[static_cast<std::size_t>(p.walkway)];
  const Road& road = map_.roads[static_cast<std::size_t>(w.road)];
  const int node = p.to_end ? road.to_node : road.from_node;
  const int arm = p.to_end ? (road.arm + 2) % 4 : road.arm;
  const int cw = map_.crosswalk_at(node, arm);
  if (cw >= 0 && rng_.chance(0.6)) {
    const Crosswalk& c = map_.crosswalks[static_cast<std::size_t>(cw)];
    p.waypoints.push_back(w.side > 0 ? c.left_point : c.right_point);
    p.waypoints.push_back(w.side > 0 ? c.right_point : c.left_point);
    p.walkway = 2 * w.road + (w.side > 0 ? 1 : 0);  // the other side's walkway
    p.to_end = !p.to_end;
    return;
  }
  p.waypoints.push_back(p.to_end ? w.to_end : w.from_end);
  p.to_end = !p.to_end;
}

void Simulation::spawn_pedestrian(Pedestrian& p) {
  p.walkway = rng_.integer(0, static_cast<int>(map_.walkways.size()) - 1);
  const Walkway& w = map_.walkways[static_cast<std::size_t>(p.walkway)];
  const double u = rng_.uniform(0.05, 0.95);
  p.p = w.from_end + u * (w.to_end - w.from_end);
  p.to_end = rng_.chance(0.5);
  p.speed = rng_.uniform(0.9, 1.7);
  const Vec2 d = (p.to_end ? w.to_end : w.from_end) - p.p;
  p.yaw = std::atan2(d.y, d.x);
}

void Simulation::step_pedestrian(Pedestrian& p, double t, double dt) {
  p.current_speed = 0.0;
  if (t < p.pause_until_s) return;
  if (rng_.chance(0.004)) {  // about one pause per 25 s
    p.pause_until_s = t + rng_.uniform(1.0, 5.0);
    return;
  }
  double budget = p.speed * dt;
  while (budget > 1e-9) {
    if (p.waypoints.empty()) plan_walk(p);
    const Vec2 d = p.waypoints.front() - p.p;
    const double dist = d.norm();
    if (dist > 1e-9) p.yaw = std::atan2(d.y, d.x);
    if (dist <= budget) {
      p.p = p.waypoints.front();
      p.waypoints.pop_front();
      budget -= dist;
    } else {
      p.p = p.p + (budget / dist) * d;
      budget = 0.0;
    }
  }
  p.current_speed = p.speed;
}

struct VehicleType {
  const char* category;
  double weight, l_lo, l_hi, w_lo, w_hi, h_lo, h_hi, v_lo, v_hi;
};
constexpr VehicleType kVehicleTypes[] = {
    {"vehicle.car", 0.80, 4.1, 5.0, 1.75, 2.0, 1.45, 1.8, 9.0, 14.5},
    {"vehicle.truck", 0.08, 6.0, 7.5, 2.3, 2.5, 2.8, 3.3, 8.0, 12.0},
    {"vehicle.motorcycle", 0.06, 2.0, 2.3, 0.75, 0.9, 1.3, 1.5, 9.0, 14.0},
    {"vehicle.bicycle", 0.06, 1.7, 1.9, 0.55, 0.7, 1.5, 1.8, 4.0, 6.0},
};

SceneTracks Simulation::run() {
  // Vehicles (the first one is the ego).
  for (int k = 0; k < o_.vehicles; ++k) {
    Vehicle v;
    std::vector<double> weights;
    for (const VehicleType& t : kVehicleTypes) weights.push_back(t.weight);
    const VehicleType& type = kVehicleTypes[choose_weighted(rng_, weights)];
    v.category = k == 0 ? "vehicle.car" : type.category;
    const VehicleType& sized = k == 0 ? kVehicleTypes[0] : type;
    v.length = rng_.uniform(sized.l_lo, sized.l_hi);
    v.width = rng_.uniform(sized.w_lo, sized.w_hi);
    v.height = rng_.uniform(sized.h_lo, sized.h_hi);
    v.wheelbase = VehicleLimits::wheelbase_m(v.length);
    v.v0 = rng_.uniform(sized.v_lo, sized.v_hi);
    v.a_max = rng_.uniform(1.4, 2.6);
    v.b_comf = rng_.uniform(2.0, 3.0);
    v.headway_s = rng_.uniform(1.1, 1.9);
    v.s0 = rng_.uniform(2.0, 3.0);
    v.a_lat = rng_.uniform(1.8, 2.8);
    if (!spawn_vehicle(v)) continue;
    const double total = o_.warmup_seconds + o_.scene_seconds;
    if (rng_.chance(o_.start_from_rest_probability)) {
      v.v = 0.0;
      v.hold_until_s = rng_.uniform(0.0, total - 8.0);
    } else {
      v.v = std::min(v.v0, 12.0) * rng_.uniform(0.5, 1.0);
    }
    if (rng_.chance(o_.stop_event_probability)) {
      v.stop_time_s = rng_.uniform(0.0, total - 10.0);
      v.stop_duration_s = rng_.uniform(2.0, 8.0);
    }
    vehicles_.push_back(std::move(v));
  }
  if (vehicles_.empty()) throw std::logic_error("simulate_scene: no room for a single vehicle on map " + map_.name);
  for (int k = 0; k < o_.pedestrians && !map_.walkways.empty(); ++k) {
    Pedestrian p;
    spawn_pedestrian(p);
    pedestrians_.push_back(std::move(p));
  }

  SceneTracks out;
  out.n_samples = o_.samples();
  const std::size_t n_samples = static_cast<std::size_t>(out.n_samples);
  // Annotated: all vehicles but the ego, the pedestrians, then the static agents.
  std::vector<AgentTrack> tracks(vehicles_.size() - 1 + pedestrians_.size());
  for (std::size_t k = 1; k < vehicles_.size(); ++k) {
    AgentTrack& t = tracks[k - 1];
    t.kind = AgentKind::kDrivingVehicle;
    t.category = vehicles_[k].category;
    t.width_m = vehicles_[k].width;
    t.length_m = vehicles_[k].length;
    t.height_m = vehicles_[k].height;
  }
  for (std::size_t k = 0; k < pedestrians_.size(); ++k) {
    AgentTrack& t = tracks[vehicles_.size() - 1 + k];
    t.kind = AgentKind::kPedestrian;
    t.category = rng_.chance(0.9) ? "human.pedestrian.adult" : "human.pedestrian.child";
    const bool child = t.category == "human.pedestrian.child";
    t.width_m = rng_.uniform(0.55, 0.8) * (child ? 0.8 : 1.0);
    t.length_m = rng_.uniform(0.55, 0.9) * (child ? 0.8 : 1.0);
    t.height_m = rng_.uniform(1.55, 1.95) * (child ? 0.7 : 1.0);
  }
  for (AgentTrack& t : tracks) {
    t.poses.reserve(n_samples);
    t.speed_mps.reserve(n_samples);
  }

  const int steps_per_sample = static_cast<int>(std::lround(kSampleDt_s / o_.sim_step_s));
  const int warmup_steps = static_cast<int>(std::lround(o_.warmup_seconds / o_.sim_step_s));
  const int total_steps = warmup_steps + (out.n_samples - 1) * steps_per_sample;
  for (int step = 0; step <= total_steps; ++step) {
    const double t = step * o_.sim_step_s;
    if (step >= warmup_steps && (step - warmup_steps) % steps_per_sample == 0) {
      out.ego_poses.push_back({vehicles_[0].centre(), vehicles_[0].yaw});
      for (std::size_t k = 1; k < vehicles_.size(); ++k) {
        tracks[k - 1].poses.push_back({vehicles_[k].centre(), vehicles_[k].yaw});
        tracks[k - 1].speed_mps.push_back(static_cast<float>(vehicles_[k].v));
      }
      for (std::size_t k = 0; k < pedestrians_.size(); ++k) {
        AgentTrack& tr = tracks[vehicles_.size() - 1 + k];
        tr.poses.push_back({pedestrians_[k].p, pedestrians_[k].yaw});
        tr.speed_mps.push_back(static_cast<float>(pedestrians_[k].current_speed));
      }
    }
    if (step == total_steps) break;
    for (std::size_t k = 0; k < vehicles_.size(); ++k) step_vehicle(k, t, o_.sim_step_s);
    for (Pedestrian& p : pedestrians_) step_pedestrian(p, t, o_.sim_step_s);
  }

  // Static agents: parked cars on free parking spots, cones and barriers on walkways.
  std::vector<std::size_t> spots(map_.parking_spots.size());
  for (std::size_t k = 0; k < spots.size(); ++k) spots[k] = k;
  for (std::size_t k = 0; k < spots.size(); ++k) {  // Fisher-Yates with our own RNG
    const std::size_t j = k + static_cast<std::size_t>(rng_.integer(0, static_cast<int>(spots.size() - k) - 1));
    std::swap(spots[k], spots[j]);
  }
  auto add_static = [&](AgentKind kind, std::string category, double w, double l, double h, Pose2 pose) {
    AgentTrack t;
    t.kind = kind;
    t.category = std::move(category);
    t.width_m = w;
    t.length_m = l;
    t.height_m = h;
    t.poses.assign(n_samples, pose);
    t.speed_mps.assign(n_samples, 0.0f);
    tracks.push_back(std::move(t));
  };
  for (int k = 0; k < o_.parked_vehicles && static_cast<std::size_t>(k) < spots.size(); ++k) {
    Pose2 pose = map_.parking_spots[spots[static_cast<std::size_t>(k)]];
    pose.yaw_rad = geometry::wrap_angle(pose.yaw_rad + rng_.normal(0.0, 0.03));
    add_static(AgentKind::kParkedVehicle, "vehicle.car", rng_.uniform(1.75, 2.0), rng_.uniform(4.1, 4.9),
               rng_.uniform(1.45, 1.8), pose);
  }
  for (int k = 0; k < o_.static_objects && !map_.walkways.empty(); ++k) {
    const Walkway& w = map_.walkways[static_cast<std::size_t>(rng_.integer(0, static_cast<int>(map_.walkways.size()) - 1))];
    const Vec2 p = w.from_end + rng_.uniform(0.1, 0.9) * (w.to_end - w.from_end);
    const bool cone = rng_.chance(0.5);
    add_static(AgentKind::kStaticObject, cone ? "movable_object.trafficcone" : "movable_object.barrier",
               cone ? 0.4 : 2.0, cone ? 0.4 : 0.5, cone ? 0.7 : 1.0, {p, rng_.uniform(-3.14159, 3.14159)});
  }
  out.agents = std::move(tracks);
  return out;
}

}  // namespace

std::string TrafficOptions::validate() const {
  if (!(scene_seconds >= 7.0 && scene_seconds <= 600.0))
    return "scene_seconds = " + std::to_string(scene_seconds) + " must be in [7, 600] (6 s of future + 1 past)";
  if (std::abs(scene_seconds * 2.0 - std::round(scene_seconds * 2.0)) > 1e-9)
    return "scene_seconds = " + std::to_string(scene_seconds) + " must be a multiple of 0.5 s";
  if (!(warmup_seconds >= 0.0 && warmup_seconds <= 120.0)) return "warmup_seconds = " + std::to_string(warmup_seconds) + " must be in [0, 120]";
  if (!(sim_step_s > 0.0) || std::abs(0.5 / sim_step_s - std::round(0.5 / sim_step_s)) > 1e-9 || sim_step_s > 0.5)
    return "sim_step_s = " + std::to_string(sim_step_s) + " must divide 0.5 s";
  if (std::abs(warmup_seconds / sim_step_s - std::round(warmup_seconds / sim_step_s)) > 1e-9)
    return "warmup_seconds = " + std::to_string(warmup_seconds) + " must be a multiple of sim_step_s";
  if (vehicles < 1 || vehicles > 500) return "vehicles = " + std::to_string(vehicles) + " must be in [1, 500] (one is the ego)";
  if (pedestrians < 0 || pedestrians > 1000) return "pedestrians = " + std::to_string(pedestrians) + " must be in [0, 1000]";
  if (parked_vehicles < 0 || static_objects < 0) return "parked_vehicles and static_objects must be >= 0";
  for (const double p : {lane_change_probability, stop_event_probability, start_from_rest_probability, full_stop_probability}) {
    if (!(p >= 0.0 && p <= 1.0)) return "probabilities must be in [0, 1], got " + std::to_string(p);
  }
  return {};
}

int TrafficOptions::samples() const { return static_cast<int>(std::lround(scene_seconds / kSampleDt_s)); }

SceneTracks simulate_scene(const RoadMap& map, const TrafficOptions& options, std::uint64_t seed) {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw InputError("TrafficOptions." + problem);
  }
  return Simulation(map, options, seed).run();
}

}  // namespace covernet::synth
