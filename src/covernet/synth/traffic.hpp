#pragma once
// Traffic on a RoadMap: vehicles that follow lanes with a kinematic bicycle model
// steered by pure pursuit, and a driver model (IDM car following towards a desired
// speed, slowing for curvature ahead and inside intersections, yielding to cross traffic
// already in an intersection, sometimes a full stop before entering, random turn choices
// at every intersection, occasional lane changes, stops and starts from rest);
// pedestrians walking the walkways and crossing at crosswalks; parked cars and static
// movable objects. Sampled at 2 Hz for the annotations.

#include <cstdint>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"
#include "covernet/synth/road_map.hpp"

namespace covernet::synth {

// Vehicle kinematic limits; the tests bound the recorded motion with them.
struct VehicleLimits {
  static constexpr double kMaxSteer_rad = 0.6;       // front wheel angle
  static constexpr double kMaxSteerRate_radps = 0.8;
  static constexpr double kMaxAccel_mps2 = 3.0;
  static constexpr double kMaxDecel_mps2 = 6.0;
  static constexpr double kWheelbasePerLength = 0.6;  // wheelbase = 0.6 * box length
  static double wheelbase_m(double length_m) { return kWheelbasePerLength * length_m; }
};

enum class AgentKind { kDrivingVehicle, kParkedVehicle, kPedestrian, kStaticObject };

struct AgentTrack {
  AgentKind kind = AgentKind::kDrivingVehicle;
  std::string category;                     // nuScenes category name, e.g. "vehicle.car"
  double width_m = 0, length_m = 0, height_m = 0;
  std::vector<geometry::Pose2> poses;       // box centre and yaw, one per sample (2 Hz)
  std::vector<float> speed_mps;             // per sample, for the attribute
};

struct SceneTracks {
  std::vector<AgentTrack> agents;  // annotated agents
  std::vector<geometry::Pose2> ego_poses;  // the (unannotated) ego vehicle, per sample
  int n_samples = 0;
};

struct TrafficOptions {
  double scene_seconds = 20.0;      // recorded; samples = scene_seconds * 2
  double warmup_seconds = 8.0;      // simulated before the first sample
  double sim_step_s = 0.1;          // must divide 0.5 s
  int vehicles = 26;                // driving vehicles incl. ego (fewer when the map is full)
  int pedestrians = 14;
  int parked_vehicles = 10;         // on parking strips (when the map has any)
  int static_objects = 6;           // cones and barriers on walkways
  double lane_change_probability = 0.3;   // per road lane entered (2-lane maps)
  double stop_event_probability = 0.15;   // per vehicle and scene: stop mid-road a while
  double start_from_rest_probability = 0.15;
  double full_stop_probability = 0.3;     // per intersection approach
  std::string validate() const;
  int samples() const;
};

SceneTracks simulate_scene(const RoadMap& map, const TrafficOptions& options, std::uint64_t seed);

}  // namespace covernet::synth
