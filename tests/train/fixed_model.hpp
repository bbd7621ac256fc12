#pragma once
// A model of the learned-predictor tests whose output is known by hand: see below.

#include <torch/torch.h>

#include "covernet/model/model_inputs.hpp"
#include "covernet/model/trajectory_model.hpp"

namespace covernet::testing {

// An MTP-shaped model (3 modes of 2 points, 4 x 4 rasters) whose mode m, point t of agent
// b is, in the agent frame, (m + R, t + 1 + speed): R the red value of the raster's first
// pixel in [0, 1], speed the state's column 0; probabilities (0.2, 0.5, 0.3). Checks the
// state as every real model does, and records whether it ran in training mode and with
// gradients.
class FixedModelImpl : public model::TrajectoryModelImpl {
 public:
  FixedModelImpl() {
    config_.kind = config::ModelKind::kMtp;
    config_.num_modes = 3;
    config_.horizon_points = 2;
    config_.input_rows = 4;
    config_.input_cols = 4;
    register_parameter("unused", torch::zeros({1}));
  }
  model::ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) override {
    model::check_state(state, "FixedModel");
    saw_training = is_training();
    saw_grad = torch::GradMode::is_enabled();
    const auto b = images.size(0);
    auto modes = torch::zeros({b, 3, 2, 2});
    for (int i = 0; i < b; ++i) {
      for (int m = 0; m < 3; ++m) {
        for (int t = 0; t < 2; ++t) {
          modes[i][m][t][0] = m + images[i][0][0][0].item<float>();
          modes[i][m][t][1] = t + 1 + state[i][0].item<float>();
        }
      }
    }
    model::ModelOutput out;
    out.modes = modes;
    out.probabilities = torch::tensor({0.2f, 0.5f, 0.3f}).repeat({b, 1});
    return out;
  }
  torch::Tensor loss(const model::ModelOutput&, const torch::Tensor&, const torch::Tensor&) override {
    return torch::zeros({});
  }
  const model::ModelConfig& config() const override { return config_; }
  bool saw_training = true, saw_grad = true;

 private:
  model::ModelConfig config_;
};

}  // namespace covernet::testing
