#pragma once
// The experiment's bridge to train/ (libtorch). Compiled against train/train.hpp only
// when COVERNET_EXPERIMENT_WITH_TRAIN is defined (the build has covernet_train); without
// it every function below throws InputError saying the build has no libtorch, so the
// rest of the experiment (data, sets, baselines, report) builds and runs everywhere.

#include <filesystem>
#include <memory>
#include <string>

#include "covernet/config/distributed_env.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::experiment {

bool learned_models_available();

// The libtorch the learned models run on, for the record of where a result came from:
// "libtorch 1.13.0, CPU only", "libtorch 2.11.0, CUDA, 1 GPU visible", or "none
// (built without libtorch)".
std::string learned_models_backend();

struct TrainOutcome {
  std::filesystem::path best_checkpoint;
  int epochs_done = 0;
  double best_val_min_ade_5 = 0.0;
};

// train::set_compute_threads(config.threads), then train::train(config, run_dir, ...).
TrainOutcome train_learned_model(const config::TrainConfig& config, const std::filesystem::path& run_dir,
                                 bool resume, bool show_progress, const config::DistributedEnv& distributed);

// train::load_predictor, the model on `device` (train/device.hpp's spellings).
std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables& tables, int top,
                                                           const std::string& device);

}  // namespace covernet::experiment
