#include "covernet/data/nuscenes/predict_helper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/helper_json.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/io/atomic_file.hpp"
#include "tiny_dataroot.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;
using covernet::testing::TinyWorld;
using nlohmann::json;

class TinyHelper : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(covernet::testing::temp_dir("data_helper"));
    TinyWorld().write(*dir_);
    tables_ = new Tables(Tables::load(*dir_, "v1.0-tiny"));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete tables_;
    delete dir_;
  }
  static fs::path* dir_;
  static Tables* tables_;
};
fs::path* TinyHelper::dir_ = nullptr;
Tables* TinyHelper::tables_ = nullptr;

TEST_F(TinyHelper, SecondsBecomeAnnotationsAsInTheDevkit) {
  const PredictHelper h(*tables_);
  // From t = 0: every later sample is within 6 s + 0.15 s; at most 12.
  EXPECT_EQ(h.future(0, 6.0).size(), 5u);
  // 1 s: at most int(2 * 1) = 2 annotations, both within 1.15 s.
  EXPECT_EQ(h.future(0, 1.0), (std::vector<RecordIndex>{1, 2}));
  // 0.9 s: int(1.8) = 1 annotation.
  EXPECT_EQ(h.future(0, 0.9), (std::vector<RecordIndex>{1}));
  // From t = 4 s, 2 s back: 3.5 and 3.0 s are kept; 1.0 s is 3 s away (> 2.15 s).
  EXPECT_EQ(h.past(5, 2.0), (std::vector<RecordIndex>{4, 3}));
  // The gap: from t = 1 s forward 1 s, the next sample is 2 s away: nothing.
  EXPECT_TRUE(h.future(2, 1.0).empty());
  EXPECT_TRUE(h.future(0, 0.0).empty());
  EXPECT_TRUE(h.past(0, 2.0).empty());
}

TEST_F(TinyHelper, KinematicsAndTheirNaNRules) {
  const PredictHelper h(*tables_);
  EXPECT_FALSE(h.speed_mps(0));              // no previous annotation
  EXPECT_DOUBLE_EQ(*h.speed_mps(1), 10.0);   // 5 m in 0.5 s
  EXPECT_DOUBLE_EQ(*h.speed_mps(2), std::sqrt(37.0) / 0.5);
  EXPECT_FALSE(h.speed_mps(3));              // 2 s since the previous one > 1.5 s
  EXPECT_TRUE(h.speed_mps(3, 2.5));          // unless allowed
  EXPECT_DOUBLE_EQ(*h.speed_mps(4), 12.0);
  EXPECT_FALSE(h.acceleration_mps2(1));      // the previous speed is unknown
  EXPECT_NEAR(*h.acceleration_mps2(2), (std::sqrt(37.0) / 0.5 - 10.0) / 0.5, 1e-12);
  EXPECT_FALSE(h.acceleration_mps2(4));      // speed at 3 is unknown
  EXPECT_NEAR(*h.acceleration_mps2(5), (14.0 - 12.0) / 0.5, 1e-9);
  EXPECT_NEAR(*h.heading_change_rate_radps(1), 0.1 / 0.5, 1e-12);
  EXPECT_FALSE(h.heading_change_rate_radps(3));
  // 3.1 -> -3.1 rad turns left by 2 pi - 6.2 rad, not right by 6.2.
  EXPECT_NEAR(*h.heading_change_rate_radps(5), (2 * std::numbers::pi - 6.2) / 0.5, 1e-9);
}

TEST_F(TinyHelper, AgentSampleInAgentAndGlobalFrames) {
  const PredictHelper h(*tables_);
  const AgentSample s = h.agent_sample(TinyWorld::agent(0));
  EXPECT_EQ(s.instance_token, TinyWorld::instance());
  EXPECT_EQ(s.sample_token, TinyWorld::sample(0));
  EXPECT_EQ(s.category, "vehicle.car");
  EXPECT_EQ(s.map_name, "boston-seaport");
  EXPECT_TRUE(s.past_agent.empty());
  ASSERT_EQ(s.future_agent.size(), 5u);
  // Facing east at the origin: ahead (+y) is global +x, right (+x) is global -y.
  const double expected[5][2] = {{0, 5}, {-1, 11}, {-1, 30}, {-1, 36}, {-1, 43}};
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(s.future_agent[i].x, expected[i][0], 1e-12) << i;
    EXPECT_NEAR(s.future_agent[i].y, expected[i][1], 1e-12) << i;
    EXPECT_EQ(s.future_global[i].x, TinyWorld::kX[i + 1]);
  }
  const AgentSample late = h.agent_sample(TinyWorld::agent(5));
  ASSERT_EQ(late.past_global.size(), 2u);
  EXPECT_EQ(late.past_global[0].x, 36.0);  // newest first
  EXPECT_EQ(late.past_global[1].x, 30.0);
  const ModelKinematics k = model_input_kinematics(h.agent_sample(TinyWorld::agent(3)));
  EXPECT_EQ(k.speed_valid, 0.0f);
  EXPECT_EQ(k.speed_mps, 0.0f);
}

TEST_F(TinyHelper, BadTokensAreNamed) {
  const PredictHelper h(*tables_);
  auto error = [&](const std::string& token) {
    try {
      h.agent_sample(token);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error("nounderscore"), "agent token 'nounderscore': expected <instance>_<sample>");
  const std::string unknown = covernet::testing::tiny_token('d', 5) + "_" + TinyWorld::sample(0);
  EXPECT_EQ(error(unknown), "agent token '" + unknown + "': instance " +
                                covernet::testing::tiny_token('d', 5) + " is not in instance.json");
  AgentSampleOptions bad;
  bad.future_s = -1;
  EXPECT_NE(bad.validate().find("future_s"), std::string::npos);
  EXPECT_THROW(h.agent_sample(0, bad), InputError);
}

TEST(DevkitAngleDiff, WrapsLikeTheDevkit) {
  EXPECT_NEAR(devkit_angle_diff(0.1, -0.1, 2 * std::numbers::pi), 0.2, 1e-15);
  EXPECT_NEAR(devkit_angle_diff(-3.1, 3.1, 2 * std::numbers::pi), 2 * std::numbers::pi - 6.2, 1e-12);
  EXPECT_NEAR(devkit_angle_diff(3.1, -3.1, 2 * std::numbers::pi), 6.2 - 2 * std::numbers::pi, 1e-12);
}

void expect_points(const json& ours, const json& ref, const std::string& what) {
  ASSERT_EQ(ours.size(), ref.size()) << what;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(ours[i][c].get<double>(), ref[i][c].get<double>(), 1e-6) << what << " point " << i;
    }
  }
}

void expect_number_or_null(const json& ours, const json& ref, const std::string& what) {
  if (ref.is_null()) {
    EXPECT_TRUE(ours.is_null()) << what << ": " << ours;
  } else {
    ASSERT_TRUE(ours.is_number()) << what;
    EXPECT_NEAR(ours.get<double>(), ref.get<double>(), 1e-6) << what;
  }
}

TEST(DevkitReference, Scene0103EqualsThePredictHelper) {
  COVERNET_REQUIRE_SHARED("reference/helper_scene-0103.json");
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  const fs::path root = covernet::testing::shared_data() / "nuscenes-mini-real";
  const json reference =
      json::parse(io::read_file(covernet::testing::shared_data() / "reference/helper_scene-0103.json"));
  ASSERT_EQ(reference.size(), 43u);
  const Tables tables = Tables::load(root, "v1.0-mini");
  const PredictHelper helper(tables);
  // The reference holds exactly scene-0103's mini_val tokens.
  const PredictionSplit val = load_prediction_split(root, "mini_val");
  std::size_t in_split = 0;
  for (const std::string& t : val.tokens) in_split += reference.contains(t);
  EXPECT_EQ(in_split, 43u);
  int nulls = 0;
  for (const auto& [token, ref] : reference.items()) {
    const json ours = helper_record_json(helper.agent_sample(token));
    for (const char* key : {"past_2s_agent", "past_2s_global", "future_6s_agent", "future_6s_global"}) {
      expect_points(ours.at(key), ref.at(key), token + " " + key);
    }
    for (const char* key : {"velocity", "acceleration", "heading_change_rate"}) {
      expect_number_or_null(ours.at(key), ref.at(key), token + " " + key);
      nulls += ref.at(key).is_null();
    }
    for (const char* key : {"map", "category", "instance", "sample"}) {
      EXPECT_EQ(ours.at(key), ref.at(key)) << token << " " << key;
    }
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(ours.at("translation")[i].get<double>(), ref.at("translation")[i].get<double>(), 1e-9);
    }
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_NEAR(ours.at("rotation")[i].get<double>(), ref.at("rotation")[i].get<double>(), 1e-12);
    }
    // Exactly the reference's keys.
    EXPECT_EQ(ours.size(), ref.size()) << token;
    for (const auto& [key, value] : ref.items()) EXPECT_TRUE(ours.contains(key)) << key;
  }
  EXPECT_GT(nulls, 0);  // the reference exercises the NaN rule
}

}  // namespace
}  // namespace covernet::data::nuscenes
