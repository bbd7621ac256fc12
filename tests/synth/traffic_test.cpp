#include "covernet/synth/traffic.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace covernet::synth {
namespace {

using geometry::Vec2;

struct World {
  RoadMap map;
  SceneTracks tracks;
};

// Several maps (1- and 2-lane) and scenes, shared by the tests below.
const std::vector<World>& worlds() {
  static const std::vector<World> all = [] {
    std::vector<World> w;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      RoadMap map = build_road_map({}, seed, "m");
      SceneTracks tracks = simulate_scene(map, TrafficOptions{}, 100 + seed);
      w.push_back({std::move(map), std::move(tracks)});
    }
    return w;
  }();
  return all;
}

TEST(TrafficOptions, ValidateNamesTheField) {
  TrafficOptions o;
  EXPECT_EQ(o.validate(), "");
  EXPECT_EQ(o.samples(), 40);
  o.sim_step_s = 0.3;
  EXPECT_NE(o.validate().find("sim_step_s"), std::string::npos);
  o = {};
  o.scene_seconds = 5.0;
  EXPECT_NE(o.validate().find("scene_seconds"), std::string::npos);
  o = {};
  o.vehicles = 0;
  EXPECT_NE(o.validate().find("vehicles"), std::string::npos);
}

TEST(Traffic, TracksHaveOnePosePerSampleAndTheExpectedAgents) {
  for (const World& w : worlds()) {
    EXPECT_EQ(w.tracks.n_samples, 40);
    EXPECT_EQ(w.tracks.ego_poses.size(), 40u);
    std::set<AgentKind> kinds;
    for (const AgentTrack& t : w.tracks.agents) {
      EXPECT_EQ(t.poses.size(), 40u);
      EXPECT_EQ(t.speed_mps.size(), 40u);
      EXPECT_GT(t.length_m, 0.0);
      kinds.insert(t.kind);
    }
    EXPECT_TRUE(kinds.count(AgentKind::kDrivingVehicle));
    EXPECT_TRUE(kinds.count(AgentKind::kPedestrian));
    EXPECT_TRUE(kinds.count(AgentKind::kStaticObject));
  }
}

TEST(Traffic, DrivingVehiclesStayOnTheDrivableArea) {
  for (const World& w : worlds()) {
    for (const AgentTrack& t : w.tracks.agents) {
      if (t.kind != AgentKind::kDrivingVehicle && t.kind != AgentKind::kParkedVehicle) continue;
      for (const auto& p : t.poses) EXPECT_TRUE(w.map.on_drivable(p.position)) << p.position.x << ", " << p.position.y;
    }
  }
}

TEST(Traffic, PedestriansStayOnWalkwaysAndCrosswalks) {
  for (const World& w : worlds()) {
    for (const AgentTrack& t : w.tracks.agents) {
      if (t.kind != AgentKind::kPedestrian) continue;
      for (const auto& p : t.poses) {
        bool on = false;
        for (const Walkway& k : w.map.walkways) on = on || point_in_polygon(k.polygon, p.position);
        for (const Crosswalk& c : w.map.crosswalks) on = on || point_in_polygon(c.polygon, p.position);
        EXPECT_TRUE(on) << p.position.x << ", " << p.position.y;
      }
    }
  }
}

// The devkit's finite differences at 2 Hz: speed from displacement, acceleration from
// speeds, heading change rate from yaws. The bicycle model bounds the yaw change over a
// step by the distance driven times tan(max steer) / wheelbase (5% slack for arc vs chord).
TEST(Traffic, KinematicsArePhysicallyBounded) {
  const double dt = 0.5;
  double max_accel = 0.0;
  for (const World& w : worlds()) {
    for (const AgentTrack& t : w.tracks.agents) {
      if (t.kind != AgentKind::kDrivingVehicle) continue;
      const double wheelbase = VehicleLimits::wheelbase_m(t.length_m);
      std::vector<double> speed;
      for (std::size_t k = 1; k < t.poses.size(); ++k) {
        const double d = (t.poses[k].position - t.poses[k - 1].position).norm();
        speed.push_back(d / dt);
        const double dyaw = std::abs(geometry::wrap_angle(t.poses[k].yaw_rad - t.poses[k - 1].yaw_rad));
        EXPECT_LE(dyaw, 1.05 * d * std::tan(VehicleLimits::kMaxSteer_rad) / wheelbase + 1e-9)
            << t.category << " sample " << k;
      }
      for (std::size_t k = 1; k < speed.size(); ++k) {
        const double a = (speed[k] - speed[k - 1]) / dt;
        EXPECT_LT(std::abs(a), 8.0);
        max_accel = std::max(max_accel, std::abs(a));
      }
    }
  }
  EXPECT_GT(max_accel, 0.5);  // the traffic does speed up and slow down
}

TEST(Traffic, VehiclesStopStartAndChangeLanesAndTurnDifferently) {
  int stopped_then_moving = 0, moving = 0, lateral_moves = 0;
  std::set<int> turn_signs;  // -1 right, 0 straight, +1 left over 6 s windows
  for (const World& w : worlds()) {
    for (const AgentTrack& t : w.tracks.agents) {
      if (t.kind != AgentKind::kDrivingVehicle) continue;
      bool was_stopped = false;
      for (std::size_t k = 0; k < t.speed_mps.size(); ++k) {
        if (t.speed_mps[k] < 0.05f) was_stopped = true;
        else if (was_stopped && t.speed_mps[k] > 2.0f) {
          ++stopped_then_moving;
          break;
        }
      }
      if (t.speed_mps.back() > 1.0f) ++moving;
      for (std::size_t k = 0; k + 12 < t.poses.size(); k += 6) {
        const double turn = geometry::wrap_angle(t.poses[k + 12].yaw_rad - t.poses[k].yaw_rad);
        turn_signs.insert(turn > 1.2 ? 1 : turn < -1.2 ? -1 : 0);
      }
      // Lane changes on straight roads: lateral drift of ~one lane at constant heading.
      for (std::size_t k = 0; k + 8 < t.poses.size(); ++k) {
        const auto& a = t.poses[k];
        const auto& b = t.poses[k + 8];
        if (std::abs(geometry::wrap_angle(b.yaw_rad - a.yaw_rad)) > 0.05) continue;
        const Vec2 d = b.position - a.position;
        const double lateral = -std::sin(a.yaw_rad) * d.x + std::cos(a.yaw_rad) * d.y;
        if (std::abs(lateral) > 2.5 && d.norm() > 10.0) {
          ++lateral_moves;
          break;
        }
      }
    }
  }
  EXPECT_GT(stopped_then_moving, 3);
  EXPECT_GT(moving, 50);
  EXPECT_EQ(turn_signs, (std::set<int>{-1, 0, 1}));  // left, straight and right futures
  EXPECT_GT(lateral_moves, 0);
}

TEST(Traffic, SameSeedSameTracksOtherSeedOtherTracks) {
  const RoadMap map = build_road_map({}, 3, "m");
  const SceneTracks a = simulate_scene(map, {}, 9), b = simulate_scene(map, {}, 9), c = simulate_scene(map, {}, 10);
  ASSERT_EQ(a.agents.size(), b.agents.size());
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    for (std::size_t k = 0; k < a.agents[i].poses.size(); ++k) {
      EXPECT_EQ(a.agents[i].poses[k].position, b.agents[i].poses[k].position);
      EXPECT_EQ(a.agents[i].poses[k].yaw_rad, b.agents[i].poses[k].yaw_rad);
    }
  }
  EXPECT_NE(a.agents.front().poses.front().position, c.agents.front().poses.front().position);
}

}  // namespace
}  // namespace covernet::synth
