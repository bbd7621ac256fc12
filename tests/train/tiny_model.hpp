#pragma once
// Test fixtures of the training tests: a tiny TrajectoryModelImpl (a conv layer, pooling
// and one linear layer regressing M modes and their logits, MTP-like loss), synthetic
// agent samples whose future follows from their state and whose "raster" encodes it,
// and a config that fits them (3 x 32 x 32 images, 12-point futures).

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "covernet/core/random.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/model/trajectory_model.hpp"
#include "covernet/train/loader.hpp"
#include "covernet/train/train.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::testing {

inline constexpr int kTinyRows = 32, kTinyCols = 32, kTinyHorizon = 12, kTinyModes = 3;

class TinyModelImpl : public model::TrajectoryModelImpl {
 public:
  explicit TinyModelImpl(model::ModelConfig config) : config_(std::move(config)) {
    conv_ = register_module("conv", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, 4, 3).stride(2)));
    head_ = register_module("head", torch::nn::Linear(4 + train::kStateSize, kTinyModes * (kTinyHorizon * 2 + 1)));
  }

  model::ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) override {
    const auto b = images.size(0);
    auto x = torch::relu(conv_->forward(images));
    x = torch::adaptive_avg_pool2d(x, {1, 1}).flatten(1);
    auto y = head_->forward(torch::cat({x, state}, 1));
    model::ModelOutput out;
    const auto coords = y.slice(1, 0, kTinyModes * kTinyHorizon * 2);
    // Scaled so that a few metres are reachable from small initial weights.
    out.modes = coords.reshape({b, kTinyModes, kTinyHorizon, 2}) * 10.0;
    const auto logits = y.slice(1, kTinyModes * kTinyHorizon * 2);
    out.probabilities = torch::softmax(logits, 1);
    out.raw = logits;
    return out;
  }

  // Cross-entropy to the mode of smallest mean L2 distance plus that mode's smooth L1.
  torch::Tensor loss(const model::ModelOutput& out, const torch::Tensor&, const torch::Tensor& future) override {
    const auto d = (out.modes - future.unsqueeze(1)).norm(2, -1).mean(-1);  // [B, M]
    const auto best = d.argmin(1).detach();
    const auto ce = torch::nn::functional::cross_entropy(out.raw, best);
    const auto chosen = out.modes.index({torch::arange(out.modes.size(0)), best});
    return ce + torch::nn::functional::smooth_l1_loss(chosen, future);
  }

  const model::ModelConfig& config() const override { return config_; }

 private:
  model::ModelConfig config_;
  torch::nn::Conv2d conv_{nullptr};
  torch::nn::Linear head_{nullptr};
};

inline std::shared_ptr<model::TrajectoryModelImpl> make_tiny_model(const model::ModelConfig& config) {
  return std::make_shared<TinyModelImpl>(config);
}

// 32 hex digits from a kind digit and a counter (the token grammar of nuScenes).
inline std::string hex_token(char kind, int i) {
  std::string s(32, '0');
  s[0] = kind;
  const std::string n = std::to_string(i);
  s.replace(32 - n.size(), n.size(), n);
  return s;
}

// Sample i: an agent somewhere, heading somewhere, driving at speed v with lateral
// curvature c, so that its future in the agent frame is (c t^2, v t) at t = 0.5 .. 6 s.
inline std::vector<data::AgentSample> synthetic_samples(int n, std::uint64_t seed, int first_index = 0) {
  Random random(seed);
  std::vector<data::AgentSample> out;
  for (int i = 0; i < n; ++i) {
    data::AgentSample s;
    s.instance_token = hex_token('d', first_index + i);
    s.sample_token = hex_token('b', first_index + i);
    s.category = "vehicle.car";
    s.map_name = "synthetic";
    s.translation = {random.uniform(-100, 100), random.uniform(-100, 100), 0.0};
    s.yaw_rad = random.uniform(-3.0, 3.0);
    s.rotation = {std::cos(s.yaw_rad / 2), 0.0, 0.0, std::sin(s.yaw_rad / 2)};
    const double v = random.uniform(0.0, 4.0), c = random.uniform(-0.3, 0.3);
    s.speed_mps = v;
    if (i % 3 != 0) s.acceleration_mps2 = 0.0;  // every third has the devkit's NaN acceleration
    s.heading_change_rate_radps = c;
    for (int t = 1; t <= kTinyHorizon; ++t) {
      const double ts = 0.5 * t;
      s.future_agent.push_back({c * ts * ts, v * ts});
    }
    const geometry::AgentFrame frame(s.position(), s.rotation);
    s.future_global = frame.to_global(s.future_agent);
    out.push_back(std::move(s));
  }
  return out;
}

// A "raster" that shows the speed (red, left half) and the curvature (green, right half).
inline void synthetic_render(const data::AgentSample& s, std::span<std::uint8_t> rgb) {
  const double v = s.speed_mps.value_or(0.0), c = s.heading_change_rate_radps.value_or(0.0);
  const auto red = static_cast<std::uint8_t>(std::lround(v / 4.0 * 255.0));
  const auto green = static_cast<std::uint8_t>(std::lround((c + 0.3) / 0.6 * 255.0));
  for (int r = 0; r < kTinyRows; ++r) {
    for (int col = 0; col < kTinyCols; ++col) {
      std::uint8_t* p = &rgb[(static_cast<std::size_t>(r) * kTinyCols + col) * 3];
      if (col < kTinyCols / 2) p[0] = red; else p[1] = green;
    }
  }
}

// Training inputs at the tiny size: `train` synthetic samples from `seed` and `val` from
// seed + 1 (indices from 1000, so no token repeats one of the training samples), drawn by
// synthetic_render. make_model is left unset (model::make_model, from the config).
inline train::TrainInputs tiny_inputs(int train, std::uint64_t seed, int val = 0) {
  train::TrainInputs in;
  in.train_samples = synthetic_samples(train, seed);
  if (val > 0) in.val_samples = synthetic_samples(val, seed + 1, 1000);
  in.render = synthetic_render;
  in.rows = kTinyRows;
  in.cols = kTinyCols;
  return in;
}

// A config for the tiny model: 32 x 32 rasters (1 m/px, 24 m ahead, 8 behind, 16 to each
// side), one loader thread, one torch thread (bitwise reproducible).
inline train::TrainConfig tiny_config() {
  train::TrainConfig c;
  c.model.kind = config::ModelKind::kMtp;
  c.model.num_modes = kTinyModes;
  c.model.input_rows = kTinyRows;
  c.model.input_cols = kTinyCols;
  c.raster.resolution_m_per_px = 1.0;
  c.raster.ahead_m = 24;
  c.raster.behind_m = 8;
  c.raster.left_m = 16;
  c.raster.right_m = 16;
  c.optimizer = config::Optimizer::kSgd;
  c.lr = 0.01;
  c.batch_size = 4;
  c.epochs = 3;
  c.seed = 7;
  c.threads = 1;
  c.loader_threads = 2;
  c.checkpoint_every_steps = 2;
  return c;
}

}  // namespace covernet::testing
