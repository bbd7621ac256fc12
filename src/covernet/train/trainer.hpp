#pragma once
// The training loop behind train(), taking its inputs as values: the samples, the raster
// source and the model factory. train() builds them from the config (nuScenes tables,
// raster::Rasterizer, model::make_model); tests and benchmarks pass small synthetic ones.
//
// RUN_DIR after (and during) a run:
//   config.json      the config, as to_json writes it
//   last.pt          the newest checkpoint (every checkpoint_every_steps steps and at each
//                    epoch end); last.pt.prev the one before it
//   best.pt          the checkpoint of the epoch with the lowest validation minADE_5
//                    (the lowest train loss when there is no validation data)
//   log.jsonl        one JSON object per finished epoch
//   .lock            the flock that keeps a second run out
// Checkpoint contents (a libtorch archive, see checkpoint.hpp for the file header):
//   "model" (parameters and buffers), "optimizer" (its state, momentum buffers / Adam
//   moments included), "torch_rng" (the CPU generator's state, uint8), "meta" (a JSON
//   string: format, config, epoch, step_in_epoch, global_step, the epoch's running loss,
//   best so far, world size).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/data/agent_sample.hpp"
#include "covernet/model/trajectory_model.hpp"
#include "covernet/train/distributed.hpp"
#include "covernet/train/inference.hpp"
#include "covernet/train/loader.hpp"
#include "covernet/train/train.hpp"

namespace covernet::train {

using ModelFactory = std::function<std::shared_ptr<model::TrajectoryModelImpl>(const model::ModelConfig&)>;

struct TrainInputs {
  std::vector<data::AgentSample> train_samples, val_samples;
  RenderFn render;
  // The same without history (raster.history_s = 0): the fitted split's history dropout
  // (config.augmentation.history_dropout > 0) draws with it; empty otherwise.
  RenderFn render_without_history;
  int rows = 0, cols = 0;  // raster size render draws
  ModelFactory make_model;  // empty: model::make_model
};

// Test-only hooks, kept apart from the user's settings (RunOptions) and the config.
struct TrainTestHooks {
  // Returns after this many optimisation steps of this call, as if the process had been
  // killed there (checkpoints due at or before that step are written, nothing else); 0:
  // never. For resume tests.
  std::int64_t stop_after_steps = 0;
  // Called with the model as it is when train_on returns (every rank), e.g. to compare
  // the weights of ranks or of runs.
  std::function<void(const model::TrajectoryModelImpl&)> on_return;
};

// The loop: validates config.validate_optimisation(), then trains from `inputs`. Does not
// touch the process's thread count (the entry point sets it: set_compute_threads).
TrainResult train_on(const TrainConfig& config, const TrainInputs& inputs, const std::filesystem::path& run_dir,
                     const RunOptions& options, const TrainTestHooks& hooks = {});

// libtorch's intra-op threads for this process: `threads`, or every core when 0. Called
// by entry points (covernet train, the experiment's training stage), never by train_on.
void set_compute_threads(int threads);

// A checkpoint read back: the meta JSON and the model's weights loaded into a model made
// by `make_model` (empty: model::make_model) from the checkpoint's own config.
struct LoadedModel {
  nlohmann::json meta;
  TrainConfig config;
  std::shared_ptr<model::TrajectoryModelImpl> model;
};
LoadedModel load_checkpoint_model(const std::filesystem::path& checkpoint, const ModelFactory& make_model = {});

// A model's parameters and buffers flattened in registration order (for equality checks
// between runs).
std::vector<torch::Tensor> model_state_tensors(const torch::nn::Module& model);

// The learned Predictor: renders each sample with `render`, runs `model` in eval mode
// without gradients, orders the modes by probability (predict::modes_by_probability),
// keeps the `top` most probable with probabilities renormalised to sum to 1, and converts
// them from the agent frame to the global frame (geometry::AgentFrame of the sample).
// `keep_alive` is held for the predictor's lifetime (the rasterizer render refers to).
std::unique_ptr<predict::Predictor> make_learned_predictor(std::shared_ptr<model::TrajectoryModelImpl> model,
                                                           RenderFn render, int rows, int cols, int top,
                                                           std::string name, std::shared_ptr<void> keep_alive = {});

// The model run both learned entry points share (the learned Predictor and
// InferenceModel): images [n, 3, rows, cols] in [0, 1] and state [n, kStateSize], float32
// on the CPU, copied to the model's device and run as the model is (the caller holds
// eval mode and the no-grad guard); per agent the `top` most probable modes in the agent
// frame, probabilities renormalised over them (predict::modes_by_probability's order).
// `name_of(b)` names agent b in errors.
std::vector<AgentModes> run_ranked(model::TrajectoryModelImpl& model, const float* images, const float* state,
                                   std::int64_t n, int rows, int cols, int top,
                                   const std::function<std::string(std::int64_t)>& name_of);

// An InferenceModel over a model in memory (tests, a model just trained), drawn with
// `raster`: puts the model in eval mode for good. InputError when the raster's size is not
// the model's input size.
InferenceModel make_inference_model(std::shared_ptr<model::TrajectoryModelImpl> model,
                                    const raster::RasterOptions& raster);

}  // namespace covernet::train
