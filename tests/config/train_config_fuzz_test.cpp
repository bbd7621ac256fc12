// Seeded mutation fuzzing of the training config (tests/io/mutation_fuzz.hpp): every
// mutation of a valid config either parses into a config that passes its own validation
// or is an InputError naming the file and the field (or byte) at fault.

#include <gtest/gtest.h>

#include <fstream>

#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"
#include "../io/mutation_fuzz.hpp"
#include "field_path_check.hpp"
#include "../support/test_paths.hpp"

namespace covernet::config {
namespace {

namespace fs = std::filesystem;
namespace fuzz = covernet::testing::fuzz;
using nlohmann::json;

TEST(TrainConfigFuzz, MutatedConfigsParseOrNameTheFieldAtFault) {
  const json minimal = {{"model", {{"kind", "mtp"}, {"num_modes", 3}}}, {"data", {{"dataroot", "/data/nuscenes"}}}};
  json rich = json::parse(R"({
    "model": {"kind": "covernet", "backbone": "resnet18", "trajectory_set": "sets/fixed_eps4.npy",
              "input_rows": 100, "input_cols": 60, "matching": "mean", "horizon_points": 12},
    "data": {"dataroot": "/data/nuscenes", "version": "v1.0-mini", "train_split": "mini_fit",
             "select_split": "mini_select", "val_split": "mini_val", "max_train_samples": 100, "max_val_samples": 20,
             "splits": {"mini_select": {"from": "mini_train", "scenes": ["scene-1077", "scene-1094"]},
                        "mini_fit": {"from": "mini_train", "except_scenes": ["scene-1077", "scene-1094"]}}},
    "raster": {"resolution_m": 0.5, "meters_ahead": 40, "meters_behind": 10, "meters_left": 15,
               "meters_right": 15, "fade": "value", "history_s": 2.0, "devkit_parity": false},
    "optimizer": {"name": "sgd", "lr": 0.0001, "momentum": 0.9, "weight_decay": 0.0005},
    "schedule": {"lr_drop_epochs": [10, 15], "lr_drop_factor": 0.2},
    "batch_size": 16, "epochs": 25, "seed": 42, "threads": 2, "loader_threads": 3,
    "checkpoint_every_steps": 500,
    "augmentation": {"max_rotation_deg": 10, "max_shift_lateral_m": 0.5, "max_shift_longitudinal_m": 1.0,
                     "transform_probability": 0.8, "history_dropout": 0.2, "state_dropout": 0.1}})");
  const fs::path dir = covernet::testing::temp_dir("train_config_fuzz");
  const fs::path file = dir / "config.json";
  fuzz::run({minimal.dump(2), rich.dump(2)}, fuzz::scaled(4000), 51,
            {"train_config", file.string(), {file.string() + ": "}},
            [&](const std::string& input) {
              std::ofstream(file, std::ios::binary | std::ios::trunc) << input;
              // The message names the field at fault by its path in the file.
              const TrainConfig c = covernet::testing::parse_naming_the_field(
                  file.string(), input, [&] { return load_train_config(file); });
              // What parses is a config the trainer accepts, and writes back the same.
              if (const std::string problem = c.validate(); !problem.empty()) {
                throw std::logic_error("parsed but invalid: " + problem);
              }
              if (to_json(parse_train_config(to_json(c), "again")) != to_json(c)) {
                throw std::logic_error("does not round-trip through to_json");
              }
            });
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::config
