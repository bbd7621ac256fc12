#pragma once
// Fine-tuning: a fresh run's model started from another run's checkpoint (the config's
// "init" block, config/init_config.hpp; docs/training.md "Fine-tuning (init)"), and the
// frozen parameters of such a run.
//
// What is loaded: every parameter and buffer the checkpoint and the model share by name
// (load "all"), or those under "backbone." (load "backbone"), copied in place. Never the
// model's own trajectory set (the buffer "trajectory_set": a model predicts over the set
// its config names). A tensor whose shape differs, and the set-dependent head (fc2) of a
// set model whose checkpoint was trained on another set of the same size, is left as
// freshly built (re-initialised) and reported by name with both shapes; with head
// "error" that is refused instead. A checkpoint of another backbone is refused; of
// another model kind too, unless only the backbone is loaded.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "covernet/config/init_config.hpp"
#include "covernet/config/model_config.hpp"

namespace covernet::train {

// A checkpoint's model tensors by dotted name (parameters and buffers, as
// named_parameters / named_buffers name them), read onto the CPU without building its
// model, and its meta (trainer.cpp reads the archive).
struct CheckpointTensors {
  nlohmann::json meta;
  std::vector<std::pair<std::string, torch::Tensor>> tensors;
};
CheckpointTensors read_checkpoint_tensors(const std::filesystem::path& checkpoint);

struct InitReport {
  std::filesystem::path checkpoint;
  std::vector<std::string> loaded;  // names copied from the checkpoint
  struct Reinitialised {
    std::string name;
    std::vector<std::int64_t> checkpoint_shape, model_shape;
    std::string why;
  };
  std::vector<Reinitialised> reinitialised;  // left as freshly built
  std::vector<std::string> kept;             // this model's own by choice (its set; fc1/fc2 with load backbone)
  std::vector<std::string> lines;            // what the trainer prints ("covernet train: init: ...")
  nlohmann::json to_json() const;            // RUN_DIR/init.json
};

// Loads init.checkpoint into `model`, a model of `model_config` (freshly built). Throws
// InputError naming the checkpoint and the field for another backbone or kind, and with
// head "error" for each tensor it would have to re-initialise.
InitReport load_init_weights(torch::nn::Module& model, const config::ModelConfig& model_config,
                             const config::InitConfig& init);

// Sets requires_grad false on every parameter under init.freeze and returns the others
// (the optimiser's). InputError when a prefix matches no parameter (naming a few names).
std::vector<torch::Tensor> freeze_parameters(torch::nn::Module& model, const config::InitConfig& init);

// Puts the BatchNorm layers under init.freeze back into eval mode (their running
// statistics stay the checkpoint's), after model.train() put every layer in training mode.
void keep_frozen_batchnorm_in_eval(torch::nn::Module& model, const config::InitConfig& init);

}  // namespace covernet::train
