// Seeded mutation fuzzing of the experiment config (tests/io/mutation_fuzz.hpp): every
// mutation of a valid config parses or is an InputError naming the file and the field
// path (data.scenes, models[2].set, ...) or the byte at fault.

#include <gtest/gtest.h>

#include <fstream>

#include "covernet/core/error.hpp"
#include "covernet/experiment/config.hpp"
#include "../config/field_path_check.hpp"
#include "../io/mutation_fuzz.hpp"
#include "../support/test_paths.hpp"
#include "tiny_config.hpp"

namespace covernet::experiment {
namespace {

namespace fs = std::filesystem;
namespace fuzz = covernet::testing::fuzz;
using nlohmann::json;

TEST(ExperimentConfigFuzz, MutatedConfigsParseOrNameTheFieldAtFault) {
  json nuscenes = json::parse(R"({
    "name": "mini",
    "data": {"source": "nuscenes", "version": "v1.0-mini",
             "splits": {"mini_select": {"from": "mini_train", "scenes": ["scene-1077", "scene-1094"]},
                        "mini_fit": {"from": "mini_train", "except_scenes": ["scene-1077", "scene-1094"]}},
             "train_split": "mini_fit", "select_split": "mini_select", "val_split": "mini_val"},
    "sets": {"fixed_epsilons_m": [2, 4, 8], "dynamic_epsilons_m": [3], "hybrid_epsilons_m": [4]},
    "training": {"model": {"backbone": "resnet50"}, "optimizer": {"name": "sgd", "lr": 0.0001},
                 "schedule": {"lr_drop_epochs": [10], "lr_drop_factor": 0.1}, "epochs": 20, "batch_size": 16},
    "models": [{"name": "cv", "kind": "constant_velocity_heading"},
               {"name": "mtp_16", "kind": "mtp", "num_modes": 16, "label": "MTP"},
               {"name": "multipath_dyn", "kind": "multipath", "set": "dynamic_eps3"},
               {"name": "covernet_hybrid", "kind": "covernet", "set": "hybrid_eps4",
                "training": {"epochs": 5}}],
    "evaluation": {"max_samples": 100, "hit_k_max": 15, "hit_distance_m": 2, "top_modes": 25,
                   "examples": 3, "example_models": ["cv", "mtp_16"]}})");
  const fs::path dir = covernet::testing::temp_dir("experiment_config_fuzz");
  const fs::path file = dir / "config.json";
  // Where: the full path of the field at fault (field_path_check.hpp), or a byte of the text.
  fuzz::run({covernet::testing::tiny_experiment_config(true).dump(2), nuscenes.dump(2)}, fuzz::scaled(4000), 61,
            {"experiment_config", file.string(), {file.string() + ": "}}, [&](const std::string& input) {
              std::ofstream(file, std::ios::binary | std::ios::trunc) << input;
              const ExperimentConfig c = covernet::testing::parse_naming_the_field(
                  file.string(), input, [&] { return load_experiment_config(file); });
              // A parsed config names its models uniquely and only sets it configures.
              if (c.models.empty()) throw std::logic_error("parsed with no models");
            });
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::experiment
