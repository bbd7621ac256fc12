#pragma once
// The experiment's bridge to train/ (libtorch). Compiled against train/train.hpp only
// when COVERNET_EXPERIMENT_WITH_TRAIN is defined (the build has covernet_train); without
// it every function below throws InputError saying the build has no libtorch, so the
// rest of the experiment (data, sets, baselines, report) builds and runs everywhere.

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::experiment {

bool learned_models_available();

// Checks `train_json` with train::parse_train_config (messages located at `where`) and
// returns its canonical form (train::to_json of the parsed config).
nlohmann::json check_train_config(const nlohmann::json& train_json, const std::string& where);

struct TrainOutcome {
  std::filesystem::path best_checkpoint;
  int epochs_done = 0;
  double best_val_min_ade_5 = 0.0;
};

// train::train(parse_train_config(train_json), run_dir, resume).
TrainOutcome train_learned_model(const nlohmann::json& train_json, const std::string& where,
                                 const std::filesystem::path& run_dir, bool resume);

// train::load_predictor.
std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables& tables, int top);

}  // namespace covernet::experiment
