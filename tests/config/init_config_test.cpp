#include <gtest/gtest.h>
#include "../support/input_error.hpp"
#include "covernet/config/init_config.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"

namespace covernet::config {
namespace {

using nlohmann::json;

json with_init(const json& init) {
  return {{"model", {{"kind", "mtp"}, {"num_modes", 3}}}, {"data", {{"dataroot", "/data"}}}, {"init", init}};
}

std::string error_of(const json& j) {
  return testing::input_error_of([&] { parse_train_config(j, "cfg.json"); });
}

TEST(InitConfig, AbsentMeansRandomWeightsAndStaysOutOfTheJson) {
  const TrainConfig c = parse_train_config({{"model", {{"kind", "mtp"}, {"num_modes", 3}}}}, "cfg.json");
  EXPECT_FALSE(c.init.enabled());
  EXPECT_TRUE(c.init.freeze.empty());
  // Configs (and the checkpoints and stage hashes made from them) without init stay as before.
  EXPECT_FALSE(to_json(c).contains("init"));
}

TEST(InitConfig, DefaultsLoadEverythingFreezeNothingAndReinitialiseTheHead) {
  const TrainConfig c = parse_train_config(with_init({{"checkpoint", "pre/best.pt"}}), "cfg.json");
  EXPECT_TRUE(c.init.enabled());
  EXPECT_EQ(c.init.checkpoint, "pre/best.pt");
  EXPECT_EQ(c.init.load, InitLoad::kAll);
  EXPECT_TRUE(c.init.freeze.empty());
  EXPECT_EQ(c.init.head, InitHead::kReinit);
  EXPECT_EQ(to_json(c).at("init"),
            json({{"checkpoint", "pre/best.pt"}, {"load", "all"}, {"freeze", "none"}, {"head", "reinit"}}));
}

TEST(InitConfig, FreezeSpellingsAndRoundTrip) {
  for (const json& freeze : {json("none"), json("backbone"), json({"backbone.conv1", "backbone.layer1"})}) {
    const json j = with_init({{"checkpoint", "a.pt"}, {"load", "backbone"}, {"freeze", freeze}, {"head", "error"}});
    const TrainConfig c = parse_train_config(j, "cfg.json");
    EXPECT_EQ(c.init.load, InitLoad::kBackbone);
    EXPECT_EQ(c.init.head, InitHead::kError);
    EXPECT_EQ(to_json(c).at("init").at("freeze"), freeze);
    EXPECT_EQ(to_json(parse_train_config(to_json(c), "again")), to_json(c));
  }
  EXPECT_EQ(parse_train_config(with_init({{"checkpoint", "a.pt"}, {"freeze", "backbone"}}), "c").init.freeze,
            std::vector<std::string>{"backbone"});
}

TEST(InitConfig, FrozenMatchesWholeNameComponents) {
  InitConfig init;
  init.checkpoint = "a.pt";
  init.freeze = {"backbone", "fc1.weight"};
  EXPECT_TRUE(init.frozen("backbone"));
  EXPECT_TRUE(init.frozen("backbone.conv1.weight"));
  EXPECT_TRUE(init.frozen("fc1.weight"));
  EXPECT_FALSE(init.frozen("backbone2.weight"));  // a prefix of the text, not of the name
  EXPECT_FALSE(init.frozen("fc1.bias"));
  EXPECT_FALSE(init.frozen("fc2.weight"));
  EXPECT_FALSE(init.frozen("back"));
}

TEST(InitConfig, ErrorsNameTheField) {
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"lod", "all"}})), "cfg.json: init.lod: unknown field");
  EXPECT_EQ(error_of(with_init({{"load", "all"}})),
            "cfg.json: init.checkpoint: is required (the checkpoint to start from, e.g. pretrain/best.pt)");
  EXPECT_EQ(error_of(with_init({{"checkpoint", ""}})),
            "cfg.json: init.checkpoint: must not be empty (leave init out to start from random weights)");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"load", "head"}})),
            "cfg.json: init.load: 'head' is not one of all, backbone");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"head", "keep"}})),
            "cfg.json: init.head: 'keep' is not one of reinit, error");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"freeze", "all"}})),
            "cfg.json: init.freeze: 'all' is not one of none, backbone (or a list of parameter-name prefixes)");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"freeze", true}})),
            "cfg.json: init.freeze: expected \"none\", \"backbone\" or a list of parameter-name prefixes, got true");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"freeze", {"backbone", 3}}})),
            "cfg.json: init.freeze[1]: expected a string, got 3");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"freeze", {"backbone", "backbone"}}})),
            "cfg.json: init.freeze[1]: 'backbone' is listed twice");
  EXPECT_EQ(error_of(with_init({{"checkpoint", "a.pt"}, {"freeze", {"backbone."}}})),
            "cfg.json: init.freeze[0]: 'backbone.' is not a parameter-name prefix (e.g. backbone.layer1)");
  EXPECT_EQ(error_of(with_init(json::array())), "cfg.json: init: expected a JSON object, got []");
  EXPECT_EQ(error_of(with_init(nullptr)), "cfg.json: init: is null: leave the field out for its default");
}

TEST(InitConfig, FreezingWithoutACheckpointIsRefused) {
  InitConfig init;
  EXPECT_EQ(init.validate(), "");
  init.freeze = {"backbone"};
  EXPECT_EQ(init.validate(), "init.freeze: needs init.checkpoint (it would freeze random weights)");
  TrainConfig c;
  c.init = init;
  EXPECT_EQ(c.validate_optimisation(), "init.freeze: needs init.checkpoint (it would freeze random weights)");
}

}  // namespace
}  // namespace covernet::config
