#pragma once
// The learned predictors of paper §3-4 behind one interface: CoverNet (classification
// over a trajectory set), MTP (M regressed modes) and MultiPath (anchors + residuals).
// Each takes an input raster and the agent state and returns modes in the agent frame
// (+x right, +y ahead, metres) with a probability each. libtorch stays inside model/
// and train/.

#include <filesystem>
#include <memory>
#include <string>

#include <torch/torch.h>

#include "covernet/config/model_config.hpp"

namespace covernet::model {

// What a model is: config/model_config.hpp (torch-free, so configs validate in any build).
using config::ModelConfig;
using config::ModelKind;
using config::parse_model_config;
using config::to_json;

// One batch: images [B,3,rows,cols] float32 in [0,1]; state [B,S] float32 (speed,
// acceleration, yaw rate and their validity flags: data::model_input_kinematics).
struct ModelOutput {
  torch::Tensor modes;          // [B, M, T, 2] agent frame, metres
  torch::Tensor probabilities;  // [B, M], rows sum to 1
  torch::Tensor raw;            // what loss() needs (logits, residuals, ...)
};

class TrajectoryModelImpl : public torch::nn::Module {
 public:
  virtual ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) = 0;
  // Training loss of a batch against ground-truth futures [B, T, 2] (agent frame).
  virtual torch::Tensor loss(const ModelOutput& output, const torch::Tensor& state,
                             const torch::Tensor& future) = 0;
  virtual const ModelConfig& config() const = 0;
};

// Builds the model of config.kind (models.hpp says what each is), reading its set or
// anchors from config.trajectory_set and, when set, the backbone's ImageNet weights from
// config.backbone_weights. InputError for an invalid config or unreadable file.
std::shared_ptr<TrajectoryModelImpl> make_model(const ModelConfig& config);

}  // namespace covernet::model
