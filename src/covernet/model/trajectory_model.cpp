#include "covernet/model/trajectory_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/model/matching.hpp"
#include "covernet/model/models.hpp"
#include "covernet/model/physics_element.hpp"

namespace covernet::model {

namespace {

trajset::Metric metric_of(const ModelConfig& c) { return c.matching; }

std::string sizes_of(const torch::Tensor& t) {
  std::ostringstream os;
  os << t.sizes();
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------- trunk

TrunkModelImpl::TrunkModelImpl(const ModelConfig& config, std::int64_t fc2_outputs) : config_(config) {
  backbone_ = register_module("backbone", make_backbone(config.backbone));
  fc1_ = register_module("fc1", torch::nn::Linear(backbone_->feature_dim() + kStateDim, kHiddenUnits));
  fc2_ = register_module("fc2", torch::nn::Linear(kHiddenUnits, fc2_outputs));
  if (!config.backbone_weights.empty()) load_state_dict(*backbone_, config.backbone_weights);
}

torch::Tensor TrunkModelImpl::head(const torch::Tensor& images, const torch::Tensor& state) {
  if (images.dim() != 4 || images.size(1) != 3 || images.size(2) != config_.input_rows ||
      images.size(3) != config_.input_cols || images.scalar_type() != torch::kFloat32) {
    throw InputError("images: expected [B, 3, " + std::to_string(config_.input_rows) + ", " +
                     std::to_string(config_.input_cols) + "] float32 (the model's input_rows x input_cols), got " +
                     sizes_of(images));
  }
  check_state(state, "");
  if (state.size(0) != images.size(0)) {
    throw InputError("state: " + std::to_string(state.size(0)) + " rows for " + std::to_string(images.size(0)) + " images");
  }
  if (!torch::isfinite(images).all().item<bool>()) throw InputError("images hold NaN or infinite values");
  const torch::Tensor features = backbone_->forward(images);
  const torch::Tensor x = torch::cat({features, state.to(features.device())}, 1);
  return fc2_(torch::relu(fc1_(x)));
}

// ---------------------------------------------------------------- set models

SetModelImpl::SetModelImpl(const ModelConfig& config, ModelTrajectorySet set, std::int64_t fc2_outputs_per_element)
    : SetModelImpl(config, std::move(set), fc2_outputs_per_element, /*extra_fc2_outputs=*/0) {}

SetModelImpl::SetModelImpl(const ModelConfig& config, ModelTrajectorySet set, std::int64_t fc2_outputs_per_element,
                           std::int64_t extra_fc2_outputs)
    : TrunkModelImpl(config, set.size() * fc2_outputs_per_element + extra_fc2_outputs), set_(std::move(set)) {
  if (set_.horizon() != config.horizon_points) {
    throw InputError("trajectory set: " + std::to_string(set_.horizon()) + " points per trajectory, the model predicts " +
                     std::to_string(config.horizon_points));
  }
  if (!set_.is_dynamic()) fixed_buffer_ = register_buffer("trajectory_set", set_.fixed_tensor().clone());
}

torch::Tensor SetModelImpl::without_padding(const torch::Tensor& logits, const torch::Tensor& state) const {
  torch::Tensor mask = set_.padding_mask(state, logits.device());
  if (!mask.defined()) return logits;
  if (const std::int64_t extra = logits.size(1) - mask.size(1); extra > 0) {
    mask = torch::cat({mask, torch::zeros({mask.size(0), extra}, mask.options())}, 1);
  }
  return logits.masked_fill(mask, kPaddingLogit);
}

torch::Tensor SetModelImpl::elements(const torch::Tensor& state, const torch::Device& device) {
  if (set_.is_dynamic()) return set_.for_batch(state, device);
  return fixed_buffer_.to(device).unsqueeze(0).expand({state.size(0), set_.size(), set_.horizon(), 2});
}

namespace {

bool has_physics_element(const ModelConfig& c) { return c.physics_element != config::PhysicsElement::kNone; }

}  // namespace

CoverNetImpl::CoverNetImpl(const ModelConfig& config, ModelTrajectorySet set)
    : SetModelImpl(config, std::move(set), /*fc2_outputs_per_element=*/1,
                   /*extra_fc2_outputs=*/has_physics_element(config) ? 1 : 0) {
  if (has_physics_element(config)) cv_times_ = constant_velocity_times(config.horizon_points);
}

ModelOutput CoverNetImpl::forward(const torch::Tensor& images, const torch::Tensor& state) {
  const torch::Tensor logits = without_padding(head(images, state), state);  // no ReLU: logits may be negative
  ModelOutput out;
  out.raw = logits;
  out.probabilities = torch::softmax(logits, 1);
  out.modes = elements(state, logits.device());
  if (cv_times_.defined()) {
    // The physics element last: [B, K + 1, T, 2].
    out.modes = torch::cat({out.modes, constant_velocity_element(state, cv_times_, logits.device()).unsqueeze(1)}, 1);
  }
  return out;
}

torch::Tensor CoverNetImpl::loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) {
  check_future(future, output.raw.size(0), set_.horizon(), "");
  const torch::Tensor target = closest_elements(output.modes, future, metric_of(config_));
  (void)state;  // the modes already hold each agent's (materialised) set
  return classification_regression_loss(output.raw, output.modes, target, future, /*regression_weight=*/0.0);
}

MtpImpl::MtpImpl(const ModelConfig& config)
    : TrunkModelImpl(config, static_cast<std::int64_t>(config.num_modes) * (2 * config.horizon_points + 1)) {}

ModelOutput MtpImpl::forward(const torch::Tensor& images, const torch::Tensor& state) {
  const std::int64_t m = config_.num_modes, t = config_.horizon_points;
  const torch::Tensor y = head(images, state);
  ModelOutput out;
  // The devkit's layout: all coordinates first, the M mode logits last.
  out.modes = y.narrow(1, 0, m * t * 2).reshape({y.size(0), m, t, 2});
  out.raw = y.narrow(1, m * t * 2, m);
  out.probabilities = torch::softmax(out.raw, 1);
  return out;
}

torch::Tensor MtpImpl::loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) {
  (void)state;
  check_future(future, output.modes.size(0), config_.horizon_points, "");
  const torch::Tensor best = mtp_best_modes(output.modes, future, config_.mtp_angle_threshold_deg);
  return classification_regression_loss(output.raw, output.modes, best, future, config_.regression_weight);
}

MultiPathImpl::MultiPathImpl(const ModelConfig& config, ModelTrajectorySet anchors)
    : SetModelImpl(config, std::move(anchors), /*fc2_outputs_per_element=*/2 * config.horizon_points + 1) {}

ModelOutput MultiPathImpl::forward(const torch::Tensor& images, const torch::Tensor& state) {
  const std::int64_t k = set_.size(), t = set_.horizon();
  const torch::Tensor y = head(images, state);
  ModelOutput out;
  const torch::Tensor residuals = y.narrow(1, 0, k * t * 2).reshape({y.size(0), k, t, 2});
  out.modes = elements(state, y.device()) + residuals;
  out.raw = without_padding(y.narrow(1, k * t * 2, k), state);
  out.probabilities = torch::softmax(out.raw, 1);
  return out;
}

torch::Tensor MultiPathImpl::loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) {
  check_future(future, output.modes.size(0), set_.horizon(), "");
  const torch::Tensor anchors = elements(state, torch::kCPU);
  const torch::Tensor best = closest_elements(anchors, future, metric_of(config_));
  return classification_regression_loss(output.raw, output.modes, best, future, config_.regression_weight);
}

// ---------------------------------------------------------------- factory

std::shared_ptr<TrajectoryModelImpl> make_model_with_set(const ModelConfig& config, ModelTrajectorySet set) {
  if (const std::string problem = config.validate(); !problem.empty()) throw InputError("model config: " + problem);
  if (config.kind == ModelKind::kMtp) return std::make_shared<MtpImpl>(config);
  if (config.num_modes > 0 && set.size() < config.num_modes) {
    throw InputError("model config: num_modes " + std::to_string(config.num_modes) + " but the set holds " +
                     std::to_string(set.size()));
  }
  if (config.num_modes > 0 && set.size() > config.num_modes) set = set.prefix(config.num_modes);
  if (config.kind == ModelKind::kCoverNet) return std::make_shared<CoverNetImpl>(config, std::move(set));
  return std::make_shared<MultiPathImpl>(config, std::move(set));
}

std::shared_ptr<TrajectoryModelImpl> make_model(const ModelConfig& config) {
  if (const std::string problem = config.validate(); !problem.empty()) throw InputError("model config: " + problem);
  if (config.kind == ModelKind::kMtp) return std::make_shared<MtpImpl>(config);
  return make_model_with_set(config, ModelTrajectorySet::load(config.trajectory_set,
                                                     static_cast<std::size_t>(config.horizon_points),
                                                     static_cast<std::size_t>(config.num_modes)));
}

}  // namespace covernet::model
