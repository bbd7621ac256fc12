#include "covernet/config/model_config.hpp"

#include <gtest/gtest.h>
#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"

namespace covernet::config {
namespace {

std::string error_of(const nlohmann::json& j) {
  return testing::input_error_of([&] { parse_model_config(j, "cfg.json"); }, "no error");
}

TEST(ModelConfig, JsonRoundTripAndStrictParsing) {
  ModelConfig c;
  c.kind = ModelKind::kMultiPath;
  c.backbone = Backbone::kTiny;
  c.trajectory_set = "in-memory.npy";
  c.matching = trajset::Metric::kRms;
  c.num_modes = 16;
  c.regression_weight = 0.5;
  c.backbone_weights = "w.pt";
  const ModelConfig back = parse_model_config(to_json(c), "cfg.json");
  EXPECT_EQ(to_json(back), to_json(c));
  EXPECT_EQ(back.num_modes, 16);
  EXPECT_EQ(back.trajectory_set, "in-memory.npy");
  EXPECT_EQ(back.matching, trajset::Metric::kRms);
  EXPECT_EQ(to_json(c).at("kind"), "multipath");
  EXPECT_EQ(to_json(c).at("backbone"), "tiny");
  EXPECT_EQ(to_json(c).at("matching"), "rms");

  EXPECT_NE(error_of({{"kind", "mtp"}, {"num_modes", 3}, {"modes", 3}}).find("cfg.json: model.modes: unknown field"),
            std::string::npos);
  EXPECT_NE(error_of({{"kind", "mtp"}, {"num_modes", "3"}}).find("cfg.json: model.num_modes: expected an integer"),
            std::string::npos);
  EXPECT_NE(error_of({{"kind", "lstm"}}).find("model.kind: 'lstm' is not one of covernet, mtp, multipath"),
            std::string::npos);
  EXPECT_NE(error_of({{"backbone", "vgg16"}}).find("model.backbone: 'vgg16' is not one of resnet18"),
            std::string::npos);
  EXPECT_NE(error_of({{"kind", "mtp"}}).find("model: num_modes: mtp needs at least 1 mode"), std::string::npos);
  EXPECT_NE(error_of({{"kind", "covernet"}}).find("trajectory_set: covernet needs a set"), std::string::npos);
  EXPECT_NE(error_of({{"kind", "covernet"}, {"trajectory_set", "s.npy"}, {"matching", "l1"}})
                .find("model.matching: 'l1' is not one of mean, max, rms"),
            std::string::npos);
  EXPECT_NE(error_of({{"kind", "multipath"}, {"trajectory_set", "d.json"}}).find("needs dynamic_anchors: true"),
            std::string::npos);
  EXPECT_NE(error_of({{"kind", "multipath"}, {"trajectory_set", "s.npy"}, {"dynamic_anchors", true}})
                .find("dynamic_anchors: true needs a dynamic set"),
            std::string::npos);
  EXPECT_EQ(error_of({{"kind", "covernet"}, {"trajectory_set", "d.json"}}), "no error");  // dynamic CoverNet
  EXPECT_NE(error_of(nlohmann::json::array()).find("cfg.json: model must be a JSON object"), std::string::npos);
}

TEST(ModelConfig, PhysicsElementIsForCoverNetOnly) {
  const nlohmann::json covernet = {{"kind", "covernet"}, {"trajectory_set", "s.npy"}};
  EXPECT_EQ(parse_model_config(covernet, "cfg.json").physics_element, PhysicsElement::kNone);  // the default
  // Off, it is left out of the JSON: configs (and checkpoints, stage hashes) from before
  // the field existed read and write as they did.
  EXPECT_FALSE(to_json(parse_model_config(covernet, "cfg.json")).contains("physics_element"));
  nlohmann::json on = covernet;
  on["physics_element"] = "constant_velocity_heading";
  const ModelConfig c = parse_model_config(on, "cfg.json");
  EXPECT_EQ(c.physics_element, PhysicsElement::kConstantVelocityHeading);
  EXPECT_EQ(to_json(c).at("physics_element"), "constant_velocity_heading");
  EXPECT_EQ(to_json(parse_model_config(to_json(c), "cfg.json")), to_json(c));
  EXPECT_EQ(error_of({{"kind", "covernet"}, {"trajectory_set", "d.json"}, {"physics_element", "constant_velocity_heading"}}),
            "no error");  // with a dynamic set too

  on["physics_element"] = "constant_velocity";
  EXPECT_NE(error_of(on).find("cfg.json: model.physics_element: 'constant_velocity' is not one of none, "
                              "constant_velocity_heading"),
            std::string::npos);
  on["physics_element"] = true;
  EXPECT_NE(error_of(on).find("model.physics_element: expected a string"), std::string::npos);
  EXPECT_EQ(error_of({{"kind", "mtp"}, {"num_modes", 3}, {"physics_element", "constant_velocity_heading"}}),
            "cfg.json: model: physics_element = constant_velocity_heading: is for covernet only (mtp takes \"none\")");
  EXPECT_NE(error_of({{"kind", "multipath"}, {"trajectory_set", "s.npy"}, {"physics_element", "constant_velocity_heading"}})
                .find("physics_element = constant_velocity_heading: is for covernet only (multipath takes \"none\")"),
            std::string::npos);
  EXPECT_EQ(error_of({{"kind", "multipath"}, {"trajectory_set", "s.npy"}, {"physics_element", "none"}}), "no error");
}

TEST(ModelConfig, ValidateNamesFieldValueAndRule) {
  ModelConfig c;
  c.kind = ModelKind::kMtp;
  c.num_modes = 3;
  EXPECT_EQ(c.validate(), "");
  c.input_rows = 4;
  EXPECT_EQ(c.validate(), "input_rows/input_cols = 4 x 500: must be in 8 .. 4096");
  c.input_rows = 500;
  c.horizon_points = 0;
  EXPECT_EQ(c.validate(), "horizon_points = 0: must be in 1 .. 1000");
  c.horizon_points = 12;
  c.mtp_angle_threshold_deg = 181.0;
  EXPECT_NE(c.validate().find("mtp_angle_threshold_deg = 181"), std::string::npos);
}

}  // namespace
}  // namespace covernet::config
