// `covernet train` and `covernet predict --model RUN_DIR/best.pt` end to end on a small
// synthetic world: the real rasterizer (32 x 32 at 1 m/px) and the model module's MTP
// on its "tiny" backbone.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../cli/run_cli.hpp"
#include "../support/test_paths.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/synth/dataroot.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using covernet::testing::run_cli;

// A small world in dir/world: one map, short scenes, few agents.
synth::SynthOptions small_world(const fs::path& dir, int scenes, double val_fraction, double select_fraction = 0.0) {
  synth::SynthOptions o;
  o.out = dir / "world";
  o.scenes = scenes;
  o.maps = 1;
  o.val_fraction = val_fraction;
  o.select_fraction = select_fraction;
  o.traffic.scene_seconds = 10.0;
  o.traffic.vehicles = 4;
  o.traffic.pedestrians = 2;
  o.write_map_masks = false;
  o.show_progress = false;
  synth::generate_dataroot(o);
  return o;
}

// MTP on the tiny backbone over 32 x 32 rasters at 1 m/px, trained on the world's train split.
json tiny_mtp_config(const synth::SynthOptions& world, int modes) {
  return {{"model", {{"kind", "mtp"}, {"num_modes", modes}, {"backbone", "tiny"}, {"input_rows", 32}, {"input_cols", 32}}},
          {"data", {{"dataroot", world.out.string()}, {"version", world.version}, {"train_split", "train"}, {"val_split", "val"}}},
          {"raster", {{"resolution_m", 1.0}, {"meters_ahead", 24}, {"meters_behind", 8}, {"meters_left", 16},
                      {"meters_right", 16}}},
          {"optimizer", {{"lr", 1e-3}}},
          {"batch_size", 4},
          {"threads", 1}};
}

TEST(TrainCli, TrainsThenPredictsWithTheBestCheckpoint) {
  const auto dir = covernet::testing::temp_dir("train_cli");
  const synth::SynthOptions o = small_world(dir, 2, 0.5);
  json config = tiny_mtp_config(o, 3);
  config["data"]["max_train_samples"] = 16;
  config["data"]["max_val_samples"] = 6;
  config["epochs"] = 2;
  config["seed"] = 3;
  config["loader_threads"] = 2;
  io::write_text_atomic(dir / "config.json", config.dump(2));
  const std::string run = (dir / "run").string();

  auto r = run_cli("train --config " + (dir / "config.json").string() + " --out " + run, dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary.at("command"), "train");
  EXPECT_EQ(summary.at("epochs_done"), 2);
  EXPECT_EQ(summary.at("steps_done"), 8);  // 16 samples / batch 4, two epochs
  EXPECT_TRUE(fs::exists(dir / "run" / "best.pt"));
  EXPECT_NE(r.err.find("train epoch"), std::string::npos) << r.err;

  // Again without --resume: refused; with it: already finished.
  r = run_cli("train --config " + (dir / "config.json").string() + " --out " + run, dir.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
  r = run_cli("train --config " + (dir / "config.json").string() + " --out " + run + " --resume", dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;

  const std::string preds = (dir / "preds.json").string();
  r = run_cli("predict --dataroot " + (dir / "world").string() + " --version " + o.version +
                  " --split val --model " + run + "/best.pt --out " + preds + " --top 2 --quiet",
              dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json submission = json::parse(io::read_file(preds));
  ASSERT_TRUE(submission.is_array());
  ASSERT_FALSE(submission.empty());
  for (const auto& p : submission) {
    ASSERT_EQ(p.at("probabilities").size(), 2u);
    EXPECT_GE(p.at("probabilities")[0].get<double>(), p.at("probabilities")[1].get<double>());
    EXPECT_EQ(p.at("prediction").size(), 2u);
    EXPECT_EQ(p.at("prediction")[0].size(), 12u);
  }
  r = run_cli("evaluate --dataroot " + (dir / "world").string() + " --version " + o.version + " --predictions " +
                  preds + " --out " + (dir / "metrics.json").string() + " --no-off-road --quiet",
              dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // --top above the submission limit is refused.
  r = run_cli("predict --dataroot " + (dir / "world").string() + " --version " + o.version +
                  " --split val --model " + run + "/best.pt --out " + preds + " --top 30 --quiet",
              dir.string());
  EXPECT_EQ(r.exit_code, 1);
}

// best.pt is picked on select_split (here the world's train_val), never on the
// evaluation split; selecting on it, or on scenes the model was fitted on, is refused
// before any work.
TEST(TrainCli, SelectsTheBestEpochOnTheSelectionSplit) {
  const auto dir = covernet::testing::temp_dir("train_cli_select");
  json config = tiny_mtp_config(small_world(dir, 3, 0.2, 0.5), 1);
  config["data"]["select_split"] = "train_val";
  config["data"]["max_train_samples"] = 8;
  config["data"]["max_val_samples"] = 4;
  config["epochs"] = 1;
  config["loader_threads"] = 1;
  const auto train_with = [&](const json& c, const std::string& out) {
    io::write_text_atomic(dir / "config.json", c.dump(2));
    return run_cli("train --config " + (dir / "config.json").string() + " --out " + (dir / out).string(), dir.string());
  };
  auto r = train_with(config, "run");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.last_line()).at("select_split"), "train_val");
  EXPECT_NE(r.err.find("validation samples of split 'train_val' (best.pt is selected on it)"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("split 'val'"), std::string::npos) << r.err;  // the evaluation split is never loaded

  json on_eval = config;
  on_eval["data"]["select_split"] = "val";
  r = train_with(on_eval, "run_on_eval");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("data.select_split: 'val' is the val_split too"), std::string::npos) << r.err;

  json overlap = config;
  overlap["data"]["splits"] = {{"hold", {{"from", "train"}, {"scenes", {"synth-0000"}}}}};
  overlap["data"]["select_split"] = "hold";
  r = train_with(overlap, "run_overlap");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("data.select_split: 'hold' shares 1 of its 1 scenes (synth-0000) with train_split 'train'"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir / "run_overlap" / "last.pt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::train
