#pragma once
// Training of the learned models (paper §4.3) from one config file, resumable from its
// checkpoints, data-parallel over processes with c10d (RANK, WORLD_SIZE, MASTER_ADDR,
// MASTER_PORT as torchrun sets them).

#include <filesystem>
#include <memory>
#include <string>

#include "covernet/config/distributed_env.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::train {

// What to train: config/train_config.hpp (torch-free; parse, validate, to_json).
using config::DistributedEnv;
using config::learning_rate;
using config::load_train_config;
using config::parse_train_config;
using config::to_json;
using config::TrainConfig;

// How this process runs a training, as opposed to what it trains (the config).
struct RunOptions {
  bool resume = false;  // continue from RUN_DIR's last complete checkpoint
  bool show_progress = true;
  // The process group; the entry point (the CLI) reads it from RANK, WORLD_SIZE, ...
  DistributedEnv distributed;
  int prefetch_batches = 4;  // batches the loader builds ahead of the step

  std::string validate() const;  // empty when usable
};

struct TrainResult {
  std::filesystem::path best_checkpoint;  // RUN_DIR/best.pt
  std::filesystem::path last_checkpoint;  // RUN_DIR/last.pt
  int epochs_done = 0;
  double best_val_min_ade_5 = 0.0;
  std::int64_t steps_done = 0;  // optimisation steps done in all (resumed runs included)
};

// Trains into run_dir (checkpoints, log.jsonl, config.json). With options.resume,
// continues from the last complete checkpoint; a finished run returns at once. Throws
// InputError for bad input and TrainingFailure (core/error.hpp) when the loss diverges.
TrainResult train(const TrainConfig& config, const std::filesystem::path& run_dir, const RunOptions& options = {});

// A Predictor for a checkpoint (RUN_DIR/best.pt): rasters the sample with the config's
// raster params, runs the model on `device` (auto, cpu, cuda, cuda:N; train/device.hpp),
// returns the top `top` modes in the global frame. A checkpoint loads on any device,
// whichever device wrote it.
std::unique_ptr<predict::Predictor> load_predictor(const std::filesystem::path& checkpoint,
                                                   const data::nuscenes::Tables& tables,
                                                   int top = 25, const std::string& device = "auto");

}  // namespace covernet::train
