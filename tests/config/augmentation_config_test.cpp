#include "covernet/config/augmentation_config.hpp"

#include <gtest/gtest.h>
#include "../support/input_error.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"

namespace covernet::config {
namespace {

using nlohmann::json;

json minimal() {
  return {{"model", {{"kind", "mtp"}, {"num_modes", 3}}}, {"data", {{"dataroot", "/data/nuscenes"}}}};
}

std::string error_of(const json& j) {
  return testing::input_error_of([&] { parse_train_config(j, "cfg.json"); });
}

TEST(AugmentationConfig, DefaultsAreAllOffAndLeaveTheConfigAsItWas) {
  const TrainConfig c = parse_train_config(minimal(), "cfg.json");
  EXPECT_EQ(c.augmentation.max_rotation_deg, 0.0);
  EXPECT_EQ(c.augmentation.max_shift_lateral_m, 0.0);
  EXPECT_EQ(c.augmentation.max_shift_longitudinal_m, 0.0);
  EXPECT_EQ(c.augmentation.transform_probability, 1.0);
  EXPECT_EQ(c.augmentation.history_dropout, 0.0);
  EXPECT_EQ(c.augmentation.state_dropout, 0.0);
  EXPECT_FALSE(c.augmentation.any());
  EXPECT_FALSE(c.augmentation.transforms());
  // Configs without augmentation (checkpoints', the experiment's stage hashes) keep their JSON.
  EXPECT_FALSE(to_json(c).contains("augmentation"));
}

TEST(AugmentationConfig, ReadsEveryFieldAndRoundTrips) {
  json j = minimal();
  j["augmentation"] = {{"max_rotation_deg", 10},       {"max_shift_lateral_m", 0.5},
                       {"max_shift_longitudinal_m", 1.5}, {"transform_probability", 0.75},
                       {"history_dropout", 0.2},       {"state_dropout", 0.1}};
  const TrainConfig c = parse_train_config(j, "cfg.json");
  EXPECT_EQ(c.augmentation.max_rotation_deg, 10.0);
  EXPECT_EQ(c.augmentation.max_shift_lateral_m, 0.5);
  EXPECT_EQ(c.augmentation.max_shift_longitudinal_m, 1.5);
  EXPECT_EQ(c.augmentation.transform_probability, 0.75);
  EXPECT_EQ(c.augmentation.history_dropout, 0.2);
  EXPECT_EQ(c.augmentation.state_dropout, 0.1);
  EXPECT_TRUE(c.augmentation.any());
  EXPECT_TRUE(c.augmentation.transforms());
  const json out = to_json(c);
  EXPECT_EQ(out.at("augmentation"), j.at("augmentation"));
  EXPECT_EQ(parse_train_config(out, "again").augmentation, c.augmentation);
}

TEST(AugmentationConfig, WhatCountsAsOn) {
  AugmentationConfig a;
  a.transform_probability = 0.5;  // no range: nothing moves
  EXPECT_FALSE(a.transforms());
  EXPECT_FALSE(a.any());
  a.max_shift_longitudinal_m = 1.0;
  EXPECT_TRUE(a.transforms());
  a.transform_probability = 0.0;  // a range, never drawn
  EXPECT_FALSE(a.transforms());
  EXPECT_FALSE(a.any());
  a.state_dropout = 0.3;
  EXPECT_TRUE(a.any());
  EXPECT_FALSE(a.transforms());
}

TEST(AugmentationConfig, RefusalsNameTheField) {
  auto with = [](json augmentation) {
    json j = minimal();
    j["augmentation"] = std::move(augmentation);
    return error_of(j);
  };
  EXPECT_EQ(with({{"max_rotation_deg", 190}}), "cfg.json: augmentation.max_rotation_deg = 190: must be in [0, 180] "
                                                "(degrees either way)");
  EXPECT_EQ(with({{"max_rotation_deg", -1}}), "cfg.json: augmentation.max_rotation_deg = -1: must be in [0, 180] "
                                               "(degrees either way)");
  EXPECT_EQ(with({{"max_shift_lateral_m", -0.5}}),
            "cfg.json: augmentation.max_shift_lateral_m = -0.5: must be >= 0 (metres either way)");
  EXPECT_EQ(with({{"max_shift_longitudinal_m", -2}}),
            "cfg.json: augmentation.max_shift_longitudinal_m = -2: must be >= 0 (metres either way)");
  EXPECT_EQ(with({{"transform_probability", 1.5}}),
            "cfg.json: augmentation.transform_probability = 1.5: must be in [0, 1] (a probability)");
  EXPECT_EQ(with({{"history_dropout", -0.1}}),
            "cfg.json: augmentation.history_dropout = -0.1: must be in [0, 1] (a probability)");
  EXPECT_EQ(with({{"state_dropout", 2}}), "cfg.json: augmentation.state_dropout = 2: must be in [0, 1] (a probability)");
  // The reader's own rules: types, unknown keys, null.
  EXPECT_NE(with({{"max_rotation_deg", "10"}}).find("cfg.json: augmentation.max_rotation_deg: expected a number"),
            std::string::npos);
  EXPECT_EQ(with({{"rotation_deg", 10}}), "cfg.json: augmentation.rotation_deg: unknown field");
  EXPECT_NE(with({{"state_dropout", nullptr}}).find("cfg.json: augmentation.state_dropout: is null"), std::string::npos);
  EXPECT_NE(with(json::array()).find("cfg.json: augmentation"), std::string::npos);
}

TEST(AugmentationConfig, ValidateChecksConfigsBuiltInCode) {
  AugmentationConfig a;
  EXPECT_EQ(a.validate(), "");
  a.max_shift_lateral_m = std::numeric_limits<double>::infinity();
  EXPECT_EQ(a.validate(), "augmentation.max_shift_lateral_m = inf: must be >= 0 (metres either way)");
  a = {};
  a.history_dropout = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(a.validate().rfind("augmentation.history_dropout = ", 0), 0u);
  // The trainer's own check (train_on) sees it too.
  TrainConfig c;
  c.augmentation.state_dropout = -1;
  EXPECT_EQ(c.validate_optimisation(), "augmentation.state_dropout = -1: must be in [0, 1] (a probability)");
}

}  // namespace
}  // namespace covernet::config
