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

TEST(TrainCli, TrainsThenPredictsWithTheBestCheckpoint) {
  const auto dir = covernet::testing::temp_dir("train_cli");
  synth::SynthOptions o;
  o.out = dir / "world";
  o.scenes = 2;
  o.maps = 1;
  o.val_fraction = 0.5;
  o.traffic.scene_seconds = 10.0;
  o.traffic.vehicles = 4;
  o.traffic.pedestrians = 2;
  o.write_map_masks = false;
  o.show_progress = false;
  synth::generate_dataroot(o);

  const json config = {
      {"model", {{"kind", "mtp"}, {"num_modes", 3}, {"backbone", "tiny"}, {"input_rows", 32}, {"input_cols", 32}}},
      {"data",
       {{"dataroot", (dir / "world").string()},
        {"version", o.version},
        {"train_split", "train"},
        {"val_split", "val"},
        {"max_train_samples", 16},
        {"max_val_samples", 6}}},
      {"raster", {{"resolution_m", 1.0}, {"meters_ahead", 24}, {"meters_behind", 8}, {"meters_left", 16},
                  {"meters_right", 16}}},
      {"optimizer", {{"lr", 1e-3}}},
      {"batch_size", 4},
      {"epochs", 2},
      {"seed", 3},
      {"threads", 1},
      {"loader_threads", 2}};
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

}  // namespace
}  // namespace covernet::train
