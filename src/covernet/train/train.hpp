#pragma once
// Training of the learned models (paper §4.3) from one config file, resumable from its
// checkpoints, data-parallel over processes with c10d (RANK, WORLD_SIZE, MASTER_ADDR,
// MASTER_PORT as torchrun sets them).

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "covernet/model/trajectory_model.hpp"
#include "covernet/predict/predictor.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet::train {

struct TrainConfig {
  model::ModelConfig model;
  // data
  std::filesystem::path dataroot;
  std::string version = "v1.0-trainval";
  std::string train_split = "train", val_split = "val";
  std::size_t max_train_samples = 0, max_val_samples = 0;  // 0: all
  raster::RasterParams raster;
  // optimisation
  std::string optimizer = "sgd";  // "sgd" | "adam"
  double lr = 1e-4, momentum = 0.9, weight_decay = 5e-4;
  std::vector<int> lr_drop_epochs;  // lr *= lr_drop_factor at each
  double lr_drop_factor = 0.1;
  int batch_size = 64, epochs = 20;
  std::uint64_t seed = 0;
  int threads = 0, loader_threads = 0;  // 0: all cores
  int checkpoint_every_steps = 0;       // 0: only at epoch end
};

TrainConfig load_train_config(const std::filesystem::path& path);
TrainConfig parse_train_config(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const TrainConfig& config);

struct TrainResult {
  std::filesystem::path best_checkpoint;  // RUN_DIR/best.pt
  std::filesystem::path last_checkpoint;  // RUN_DIR/last.pt
  int epochs_done = 0;
  double best_val_min_ade_5 = 0.0;
  std::int64_t steps_done = 0;  // optimisation steps done in all (resumed runs included)
};

// Trains into run_dir (checkpoints, log.jsonl, config.json). With `resume`, continues
// from the last complete checkpoint; a finished run returns at once.
TrainResult train(const TrainConfig& config, const std::filesystem::path& run_dir, bool resume);

// A Predictor for a checkpoint (RUN_DIR/best.pt): rasters the sample with the config's
// raster params, runs the model, returns the top `top` modes in the global frame.
std::unique_ptr<predict::Predictor> load_predictor(const std::filesystem::path& checkpoint,
                                                   const data::nuscenes::Tables& tables,
                                                   int top = 25);

}  // namespace covernet::train
