// The synthetic dataroot read back through the data layer's loader (the same path as
// real nuScenes): tables, the train/val split of splits.json, AgentSamples for every
// split token, and the map expansion with its lanes.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "../support/test_paths.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/synth/dataroot.hpp"
#include "covernet/synth/detail/map_expansion.hpp"

namespace covernet::synth {
namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;

const fs::path& dataroot() {
  static const fs::path dir = [] {
    const fs::path d = covernet::testing::temp_dir("synth_loader");
    SynthOptions o;
    o.out = d;
    o.scenes = 6;
    o.maps = 2;
    o.seed = 11;
    o.show_progress = false;
    o.mask_resolution_m_per_px = 0.5;
    generate_dataroot(o);
    return d;
  }();
  return dir;
}

TEST(SynthThroughLoader, TablesLoadAndSplitsCarryOurNames) {
  const ns::Tables tables = ns::Tables::load(dataroot(), "v1.0-synth", {.load_ego_pose = true});
  EXPECT_EQ(tables.scene.size(), 6u);
  EXPECT_EQ(tables.sample.size(), 6u * 40u);
  EXPECT_EQ(tables.ego_pose.size(), tables.sample.size());
  const auto names = ns::available_split_names(dataroot());
  EXPECT_NE(std::find(names.begin(), names.end(), "train"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "val"), names.end());
  const ns::PredictionSplit train = ns::load_prediction_split(dataroot(), "train");
  const ns::PredictionSplit val = ns::load_prediction_split(dataroot(), "val");
  EXPECT_EQ(train.scenes.size() + val.scenes.size(), 6u);
  EXPECT_EQ(val.scenes, std::vector<std::string>{"synth-0004"});
  EXPECT_GT(train.tokens.size(), 1000u);
  EXPECT_GT(val.tokens.size(), 100u);
}

TEST(SynthThroughLoader, EverySplitTokenBuildsABoundedAgentSample) {
  const ns::Tables tables = ns::Tables::load(dataroot(), "v1.0-synth");
  const ns::PredictHelper helper(tables);
  std::size_t n = 0, moving = 0;
  for (const char* split : {"train", "val"}) {
    for (const std::string& token : ns::load_prediction_split(dataroot(), split).tokens) {
      const data::AgentSample s = helper.agent_sample(token);
      ASSERT_EQ(s.future_agent.size(), 12u) << token;
      ASSERT_GE(s.past_agent.size(), 1u) << token;
      EXPECT_EQ(s.category.rfind("vehicle.", 0), 0u);
      EXPECT_EQ(s.map_name.rfind("synth-city-", 0), 0u);
      ASSERT_TRUE(s.speed_mps.has_value());
      EXPECT_LT(*s.speed_mps, 20.0);
      if (s.acceleration_mps2) {
        EXPECT_LT(std::abs(*s.acceleration_mps2), 8.0) << token;
      }
      ASSERT_TRUE(s.heading_change_rate_radps.has_value());
      EXPECT_LT(std::abs(*s.heading_change_rate_radps), 1.5) << token;
      // The future is ahead in the agent frame (+y forward): vehicles never reverse.
      EXPECT_GT(s.future_agent.back().y, -0.5) << token;
      moving += *s.speed_mps > 1.0;
      ++n;
    }
  }
  EXPECT_GT(n, 1000u);
  EXPECT_GT(moving, n / 2);
}

// CoverNet's premise: at intersections the futures fork. Across the split's futures
// (agent frame, +x right) there are left turns, right turns and straight runs.
TEST(SynthThroughLoader, FuturesAreMultimodal) {
  const ns::Tables tables = ns::Tables::load(dataroot(), "v1.0-synth");
  const ns::PredictHelper helper(tables);
  int left = 0, right = 0, straight = 0;
  for (const std::string& token : ns::load_prediction_split(dataroot(), "train").tokens) {
    const geometry::Vec2 end = helper.agent_sample(token).future_agent.back();
    if (end.x < -8.0) ++left;
    else if (end.x > 8.0) ++right;
    else if (end.y > 20.0 && std::abs(end.x) < 2.0) ++straight;
  }
  EXPECT_GT(left, 20);
  EXPECT_GT(right, 20);
  EXPECT_GT(straight, 200);
}

// Every annotation of a driving vehicle (vehicle.*, not parked) lies on the drivable
// area as the data layer's map query sees the written polygons.
TEST(SynthThroughLoader, DrivingVehicleAnnotationsAreOnTheDrivableArea) {
  const ns::Tables tables = ns::Tables::load(dataroot(), "v1.0-synth");
  std::map<std::string, ns::MapExpansion> maps;
  for (int m = 0; m < 2; ++m) maps.emplace(map_name(m), ns::MapExpansion::load(dataroot(), map_name(m)));
  // Parked cars: the instances whose annotations carry vehicle.parked (read from the raw
  // table: the loader does not keep attributes).
  const nlohmann::json attributes = nlohmann::json::parse(io::read_file(dataroot() / "v1.0-synth" / "attribute.json"));
  std::string parked;
  for (const auto& a : attributes) {
    if (a["name"] == "vehicle.parked") parked = a["token"];
  }
  std::set<std::string> parked_instances;
  for (const auto& a : nlohmann::json::parse(io::read_file(dataroot() / "v1.0-synth" / "sample_annotation.json"))) {
    for (const auto& t : a["attribute_tokens"]) {
      if (t == parked) parked_instances.insert(a["instance_token"].get<std::string>());
    }
  }
  ASSERT_FALSE(parked_instances.empty());
  std::size_t checked = 0;
  for (std::size_t a = 0; a < tables.sample_annotation.size(); ++a) {
    const auto& ann = tables.sample_annotation[a];
    if (tables.category_of_annotation(static_cast<ns::RecordIndex>(a)).rfind("vehicle.", 0) != 0) continue;
    if (parked_instances.count(tables.instance[ann.instance].token.str())) continue;
    const ns::MapExpansion& map = maps.at(tables.map_name_of_sample(ann.sample));
    const geometry::Vec2 p{ann.translation[0], ann.translation[1]};
    const auto hits = map.records_in_box(ns::MapLayer::kDrivableArea, ns::Box::around(p, 0.01, 0.01));
    EXPECT_EQ(hits.size(), 1u) << p.x << ", " << p.y;
    ++checked;
  }
  EXPECT_GT(checked, 6u * 40u * 15u);
}

TEST(SynthThroughLoader, MapExpansionLanesAreOurCenterlines) {
  for (int m = 0; m < 2; ++m) {
    const ns::MapExpansion loaded = ns::MapExpansion::load(dataroot(), map_name(m));
    const RoadMap ours = build_road_map(MapOptions{}, map_seed(11, m), map_name(m));
    EXPECT_EQ(loaded.elements(ns::MapLayer::kDrivableArea).size(), 1u);
    EXPECT_FALSE(loaded.elements(ns::MapLayer::kPedCrossing).empty());
    EXPECT_FALSE(loaded.elements(ns::MapLayer::kWalkway).empty());
    EXPECT_EQ(loaded.elements(ns::MapLayer::kLane).size() + loaded.elements(ns::MapLayer::kLaneConnector).size(),
              ours.lanes.size());
    for (std::size_t i = 0; i < ours.lanes.size(); ++i) {
      const std::string token = lane_token(map_seed(11, m), i);
      const auto poses = loaded.lane_centerline(token, 0.5);
      ASSERT_GE(poses.size(), 2u) << token;
      // Every devkit-discretized pose lies on our centerline, heading included.
      const Path& path = ours.lanes[i].path;
      double s = 0.0;
      for (const geometry::Pose2& p : poses) {
        double best = 1e9, best_s = 0.0;
        for (double t = std::max(0.0, s - 2.0); t <= std::min(path.length_m(), s + 3.0); t += 0.01) {
          const double d = (path.pose_at(t).position - p.position).norm();
          if (d < best) {
            best = d;
            best_s = t;
          }
        }
        EXPECT_LT(best, 0.01) << token;
        EXPECT_NEAR(geometry::wrap_angle(path.pose_at(best_s).yaw_rad - p.yaw_rad), 0.0, 0.01);
        s = best_s;
      }
      const auto* conn = loaded.connectivity(token);
      ASSERT_NE(conn, nullptr);
      EXPECT_EQ(conn->outgoing.size(), ours.lanes[i].outgoing.size());
    }
  }
}

}  // namespace
}  // namespace covernet::synth
