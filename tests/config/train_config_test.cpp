#include <gtest/gtest.h>
#include "../support/input_error.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/test_paths.hpp"

namespace covernet::config {
namespace {

using nlohmann::json;

std::string error_of(const json& j) {
  return testing::input_error_of([&] { parse_train_config(j, "cfg.json"); });
}

// The smallest config: a model and a dataroot; the raster defaults (500 x 500) match the
// model's default input size.
json minimal() {
  return {{"model", {{"kind", "mtp"}, {"num_modes", 3}}}, {"data", {{"dataroot", "/data/nuscenes"}}}};
}

TEST(TrainConfig, DefaultsAreThePapersRecipe) {
  const TrainConfig c = parse_train_config(minimal(), "cfg.json");
  EXPECT_EQ(c.dataroot, "/data/nuscenes");
  EXPECT_EQ(c.version, "v1.0-trainval");
  EXPECT_EQ(c.train_split, "train");
  EXPECT_EQ(c.val_split, "val");
  EXPECT_EQ(c.optimizer, Optimizer::kSgd);
  EXPECT_DOUBLE_EQ(c.lr, 1e-4);
  EXPECT_DOUBLE_EQ(c.momentum, 0.9);
  EXPECT_DOUBLE_EQ(c.weight_decay, 5e-4);
  EXPECT_EQ(c.batch_size, 64);
  EXPECT_EQ(c.epochs, 20);
  EXPECT_TRUE(c.lr_drop_epochs.empty());
  EXPECT_EQ(c.raster.rows(), 500);
  EXPECT_EQ(c.model.kind, ModelKind::kMtp);
  EXPECT_EQ(c.model.num_modes, 3);
}

TEST(TrainConfig, RoundTripsThroughJson) {
  json j = minimal();
  j["model"]["input_rows"] = 100;
  j["model"]["input_cols"] = 60;
  j["raster"] = {{"resolution_m", 0.5}, {"meters_ahead", 40}, {"meters_behind", 10}, {"meters_left", 15},
                 {"meters_right", 15}, {"fade", "value"}, {"history_s", 2.0}};
  j["optimiser"] = {{"name", "adam"}, {"lr", 3e-4}, {"weight_decay", 0.0}};
  j["schedule"] = {{"lr_drop_epochs", {10, 15}}, {"lr_drop_factor", 0.2}};
  j["batch_size"] = 16;
  j["epochs"] = 25;
  j["seed"] = 42;
  j["threads"] = 2;
  j["loader_threads"] = 3;
  j["checkpoint_every_steps"] = 500;
  j["data"]["max_train_samples"] = 100;
  const TrainConfig c = parse_train_config(j, "cfg.json");
  EXPECT_EQ(c.optimizer, Optimizer::kAdam);
  EXPECT_DOUBLE_EQ(c.lr, 3e-4);
  EXPECT_EQ(c.lr_drop_epochs, (std::vector<int>{10, 15}));
  EXPECT_EQ(c.raster.fade, raster::FadeMode::kValue);
  EXPECT_EQ(c.raster.rows(), 100);
  EXPECT_EQ(c.raster.cols(), 60);
  EXPECT_EQ(c.max_train_samples, 100u);
  const json written = to_json(c);
  const TrainConfig back = parse_train_config(written, "written");
  EXPECT_EQ(to_json(back), written);
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(back.checkpoint_every_steps, 500);

  // load_train_config reads the same from a file.
  const auto dir = covernet::testing::temp_dir("train_config");
  io::write_text_atomic(dir / "c.json", written.dump());
  EXPECT_EQ(to_json(load_train_config(dir / "c.json")), written);
}

TEST(TrainConfig, ErrorsNameTheField) {
  json j = minimal();
  j["optimizer"] = {{"lr", -1.0}};
  EXPECT_NE(error_of(j).find("cfg.json: optimizer.lr = -1.000000: must be > 0"), std::string::npos) << error_of(j);
  j = minimal();
  j["optimizer"] = {{"name", "rmsprop"}};
  EXPECT_NE(error_of(j).find("cfg.json: optimizer.name: 'rmsprop' is not one of sgd, adam"), std::string::npos) << error_of(j);
  j = minimal();
  j["batch_sise"] = 3;
  EXPECT_NE(error_of(j).find("cfg.json: batch_sise: unknown field"), std::string::npos) << error_of(j);
  j = minimal();
  j["epochs"] = "ten";
  EXPECT_NE(error_of(j).find("cfg.json: epochs: expected an integer"), std::string::npos) << error_of(j);
  j = minimal();
  j["data"]["max_train_samples"] = -5;
  EXPECT_NE(error_of(j).find("cfg.json: data.max_train_samples: -5 must be >= 0"), std::string::npos) << error_of(j);
  j = minimal();
  j["raster"] = {{"fade", "sepia"}};
  EXPECT_NE(error_of(j).find("cfg.json: raster.fade: 'sepia' is not one of value, saturation"), std::string::npos) << error_of(j);
  j = minimal();
  j["raster"] = {{"resolution_m", 0.2}};  // 250 x 250 against the model's 500 x 500
  EXPECT_NE(error_of(j).find("cfg.json: model.input_rows/input_cols = 500 x 500: must equal the raster's size 250 x 250"), std::string::npos) << error_of(j);
  j = minimal();
  j["optimizer"] = json::object();
  j["optimiser"] = json::object();
  EXPECT_NE(error_of(j).find("keep one"), std::string::npos);
  j = minimal();
  j.erase("model");
  EXPECT_NE(error_of(j).find("cfg.json: model: is required"), std::string::npos);
  j = minimal();
  j["schedule"] = {{"lr_drop_epochs", {25}}};
  EXPECT_NE(error_of(j).find("cfg.json: schedule.lr_drop_epochs[0] = 25: must be in [1, epochs - 1]"), std::string::npos) << error_of(j);
  EXPECT_NE(error_of(json::array()).find("cfg.json: the top level must be a JSON object, got []"), std::string::npos);
  // Integers no int holds are refused, not wrapped by get<int> (4294967297 became 1).
  j = minimal();
  j["epochs"] = 4294967297ull;
  EXPECT_NE(error_of(j).find("cfg.json: epochs: 4294967297 is out of range (at most 2147483647)"), std::string::npos)
      << error_of(j);
  j = minimal();
  j["model"]["num_modes"] = 18446744073709551615ull;  // get<int64_t> gave -1
  EXPECT_NE(error_of(j).find("cfg.json: model.num_modes: 18446744073709551615 is out of range (at most 2147483647)"), std::string::npos) << error_of(j);
  j = minimal();
  j["schedule"] = {{"lr_drop_epochs", {4294967298ull}}};
  EXPECT_NE(error_of(j).find("cfg.json: schedule.lr_drop_epochs[0]: 4294967298 is not an integer in [-1000000, 1000000]"), std::string::npos)
      << error_of(j);
  j = minimal();
  j["optimizer"] = "adam";
  EXPECT_NE(error_of(j).find("cfg.json: optimizer: expected a JSON object, got \"adam\""),
            std::string::npos)
      << error_of(j);
}

// The device and speed options (issue 19): spellings, defaults, round trip, messages.
TEST(TrainConfig, DeviceAndSpeedOptions) {
  const TrainConfig d = parse_train_config(minimal(), "cfg.json");
  EXPECT_EQ(d.device, "auto");
  EXPECT_EQ(d.mixed_precision, MixedPrecision::kNone);
  EXPECT_EQ(d.accumulation_steps, 1);
  EXPECT_FALSE(d.channels_last);
  EXPECT_FALSE(d.cudnn_benchmark);
  json j = minimal();
  j["device"] = "cuda:1";
  j["mixed_precision"] = "bf16";
  j["accumulation_steps"] = 4;
  j["channels_last"] = true;
  j["cudnn_benchmark"] = true;
  const TrainConfig c = parse_train_config(j, "cfg.json");
  EXPECT_EQ(c.device, "cuda:1");  // checked against the machine when training starts
  EXPECT_EQ(c.mixed_precision, MixedPrecision::kBf16);
  EXPECT_EQ(c.accumulation_steps, 4);
  EXPECT_TRUE(c.channels_last && c.cudnn_benchmark);
  EXPECT_EQ(to_json(parse_train_config(to_json(c), "written")), to_json(c));
  j["device"] = "gpu0";
  EXPECT_NE(error_of(j).find("cfg.json: device = 'gpu0': must be auto, cpu, cuda or cuda:N"), std::string::npos)
      << error_of(j);
  j["device"] = "cpu";
  j["mixed_precision"] = "fp8";
  EXPECT_NE(error_of(j).find("cfg.json: mixed_precision: 'fp8' is not one of none, bf16, fp16"), std::string::npos)
      << error_of(j);
  j["mixed_precision"] = "fp16";
  j["accumulation_steps"] = 5;  // does not divide 64
  EXPECT_NE(error_of(j).find("cfg.json: accumulation_steps = 5: must divide batch_size = 64"), std::string::npos)
      << error_of(j);
  j["accumulation_steps"] = 0;
  EXPECT_NE(error_of(j).find("accumulation_steps = 0: must be >= 1"), std::string::npos) << error_of(j);
  EXPECT_TRUE(valid_device_name("cuda:12"));
  EXPECT_FALSE(valid_device_name("cuda:-1"));
  EXPECT_FALSE(valid_device_name("cuda:1234"));
}

TEST(TrainConfig, SelectsOnSelectSplitAndKeepsItApartFromValSplit) {
  // Without select_split, val_split picks best.pt, as it always did.
  TrainConfig c = parse_train_config(minimal(), "cfg.json");
  EXPECT_EQ(c.selection_split(), "val");
  EXPECT_EQ(c.split_roles().eval, "");
  json j = minimal();
  j["data"]["select_split"] = "train_val";
  c = parse_train_config(j, "cfg.json");
  EXPECT_EQ(c.selection_split(), "train_val");
  EXPECT_EQ(c.split_roles().eval, "val");
  EXPECT_EQ(to_json(parse_train_config(to_json(c), "again")), to_json(c));
  // Selecting on the evaluation split: refused unless asked for.
  j["data"]["select_split"] = "val";
  EXPECT_NE(error_of(j).find("cfg.json: data.select_split: 'val' is the val_split too: the best epoch would be "
                             "picked on the evaluation split (set allow_selection_on_eval_split to true"),
            std::string::npos)
      << error_of(j);
  j["data"]["allow_selection_on_eval_split"] = true;
  EXPECT_EQ(error_of(j), "");
  // Fitting on the selection split.
  j = minimal();
  j["data"]["val_split"] = "train";
  EXPECT_NE(error_of(j).find("cfg.json: data.val_split: 'train' is the train_split too"), std::string::npos)
      << error_of(j);
  // Derived splits are read and kept.
  j = minimal();
  j["data"]["splits"] = {{"hold", {{"from", "train"}, {"scenes", {"scene-0500"}}}}};
  j["data"]["select_split"] = "hold";
  c = parse_train_config(j, "cfg.json");
  ASSERT_EQ(c.splits.size(), 1u);
  EXPECT_EQ(c.splits[0].defined_at, "cfg.json: data.splits.hold");
  j["data"]["splits"]["hold"]["scenes"] = "scene-0500";
  EXPECT_NE(error_of(j).find("cfg.json: data.splits.hold.scenes: expected an array of strings"), std::string::npos)
      << error_of(j);
}

TEST(LearningRate, DropsAfterTheConfiguredEpochs) {
  TrainConfig c;
  c.lr = 0.1;
  c.epochs = 6;
  c.lr_drop_epochs = {2, 4};
  c.lr_drop_factor = 0.5;
  EXPECT_DOUBLE_EQ(learning_rate(c, 0), 0.1);
  EXPECT_DOUBLE_EQ(learning_rate(c, 1), 0.1);
  EXPECT_DOUBLE_EQ(learning_rate(c, 2), 0.05);
  EXPECT_DOUBLE_EQ(learning_rate(c, 3), 0.05);
  EXPECT_DOUBLE_EQ(learning_rate(c, 4), 0.025);
  EXPECT_DOUBLE_EQ(learning_rate(c, 5), 0.025);
  EXPECT_EQ(c.validate_optimisation(), "");
  c.lr_drop_epochs = {4, 2};
  EXPECT_NE(c.validate_optimisation().find("schedule.lr_drop_epochs[1]"), std::string::npos);
  c.lr_drop_epochs = {6};
  EXPECT_NE(c.validate_optimisation().find("schedule.lr_drop_epochs[0]"), std::string::npos);
}

}  // namespace
}  // namespace covernet::config
