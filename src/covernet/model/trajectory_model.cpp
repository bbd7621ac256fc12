#include "covernet/model/trajectory_model.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/model/matching.hpp"
#include "covernet/model/models.hpp"

namespace covernet::model {

namespace {

bool is_json(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ".json";
}

trajset::Metric metric_of(const ModelConfig& c) { return *trajset::parse_metric(c.matching); }

std::string sizes_of(const torch::Tensor& t) {
  std::ostringstream os;
  os << t.sizes();
  return os.str();
}

}  // namespace

// ---------------------------------------------------------------- config

std::string ModelConfig::validate() const {
  auto one_of = [](const std::string& v, std::initializer_list<const char*> names) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return v == n; });
  };
  if (!one_of(kind, {"covernet", "mtp", "multipath"})) return "kind: '" + kind + "' is not covernet, mtp or multipath";
  const auto& names = backbone_names();
  if (std::find(names.begin(), names.end(), backbone) == names.end()) {
    return "backbone: '" + backbone + "' is not resnet18, resnet34, resnet50 or tiny";
  }
  if (input_rows < 8 || input_rows > 4096 || input_cols < 8 || input_cols > 4096) {
    return "input_rows/input_cols: " + std::to_string(input_rows) + " x " + std::to_string(input_cols) +
           " is outside 8 .. 4096";
  }
  if (!trajset::parse_metric(matching)) return "matching: '" + matching + "' is not mean, max or rms";
  if (horizon_points < 1 || horizon_points > 1000) return "horizon_points: " + std::to_string(horizon_points) + " is outside 1 .. 1000";
  if (!std::isfinite(regression_weight) || regression_weight < 0.0) {
    return "regression_weight: " + std::to_string(regression_weight) + " is not a finite value >= 0";
  }
  if (!(mtp_angle_threshold_deg >= 0.0 && mtp_angle_threshold_deg <= 180.0)) {
    return "mtp_angle_threshold_deg: " + std::to_string(mtp_angle_threshold_deg) + " is outside 0 .. 180";
  }
  if (num_modes < 0 || num_modes > 100000) return "num_modes: " + std::to_string(num_modes) + " is outside 0 .. 100000";
  if (kind == "mtp") {
    if (num_modes < 1) return "num_modes: mtp needs at least 1 mode (1, 3, 16 or 64 in the paper)";
    if (!trajectory_set.empty()) return "trajectory_set: mtp takes no trajectory set";
    if (dynamic_anchors) return "dynamic_anchors: is for multipath only";
  } else {
    if (trajectory_set.empty()) return "trajectory_set: " + kind + " needs a set (.npy, .pkl or dynamic/hybrid .json)";
    if (kind == "covernet" && dynamic_anchors) {
      return "dynamic_anchors: is for multipath; a CoverNet set is dynamic when trajectory_set is a .json file";
    }
    if (kind == "multipath" && dynamic_anchors != is_json(trajectory_set)) {
      return dynamic_anchors ? "dynamic_anchors: true needs a dynamic set .json as trajectory_set"
                             : "trajectory_set: a .json (dynamic set) needs dynamic_anchors: true";
    }
  }
  return {};
}

ModelConfig parse_model_config(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) {
    throw InputError(located(where, "the model config must be a JSON object, got " + io::json_excerpt(j)));
  }
  ModelConfig c;
  auto field = [&](const std::string& key) { return where.empty() ? key : where + "." + key; };
  for (const auto& [key, value] : j.items()) {
    auto need = [&](bool ok, const char* type) {
      if (!ok) {
        throw InputError(located(field(key), std::string("expected ") + type + ", got " + io::json_excerpt(value)));
      }
    };
    auto get_int = [&]() {
      need(value.is_number_integer(), "an integer");
      need(!value.is_number_unsigned() || value.get<std::uint64_t>() <= 1000000, "an integer in -1e6 .. 1e6");
      const auto v = value.get<std::int64_t>();
      need(v >= -1000000 && v <= 1000000, "an integer in -1e6 .. 1e6");
      return static_cast<int>(v);
    };
    auto get_number = [&]() {
      need(value.is_number(), "a number");
      return value.get<double>();
    };
    auto get_string = [&]() {
      need(value.is_string(), "a string");
      return value.get<std::string>();
    };
    if (key == "kind") c.kind = get_string();
    else if (key == "backbone") c.backbone = get_string();
    else if (key == "backbone_weights") c.backbone_weights = get_string();
    else if (key == "input_rows") c.input_rows = get_int();
    else if (key == "input_cols") c.input_cols = get_int();
    else if (key == "trajectory_set") c.trajectory_set = get_string();
    else if (key == "matching") c.matching = get_string();
    else if (key == "num_modes") c.num_modes = get_int();
    else if (key == "dynamic_anchors") {
      need(value.is_boolean(), "true or false");
      c.dynamic_anchors = value.get<bool>();
    } else if (key == "regression_weight") c.regression_weight = get_number();
    else if (key == "mtp_angle_threshold_deg") c.mtp_angle_threshold_deg = get_number();
    else if (key == "horizon_points") c.horizon_points = get_int();
    else {
      throw InputError(located(field(key), "unknown key (known: kind, backbone, backbone_weights, input_rows, "
                                           "input_cols, trajectory_set, matching, num_modes, dynamic_anchors, "
                                           "regression_weight, mtp_angle_threshold_deg, horizon_points)"));
    }
  }
  if (const std::string problem = c.validate(); !problem.empty()) throw InputError(located(where, problem));
  return c;
}

nlohmann::json to_json(const ModelConfig& c) {
  return {{"kind", c.kind},
          {"backbone", c.backbone},
          {"backbone_weights", c.backbone_weights.string()},
          {"input_rows", c.input_rows},
          {"input_cols", c.input_cols},
          {"trajectory_set", c.trajectory_set.string()},
          {"matching", c.matching},
          {"num_modes", c.num_modes},
          {"dynamic_anchors", c.dynamic_anchors},
          {"regression_weight", c.regression_weight},
          {"mtp_angle_threshold_deg", c.mtp_angle_threshold_deg},
          {"horizon_points", c.horizon_points}};
}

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
    : TrunkModelImpl(config, set.size() * fc2_outputs_per_element), set_(std::move(set)) {
  if (set_.horizon() != config.horizon_points) {
    throw InputError("trajectory set: " + std::to_string(set_.horizon()) + " points per trajectory, the model predicts " +
                     std::to_string(config.horizon_points));
  }
  if (!set_.is_dynamic()) fixed_buffer_ = register_buffer("trajectory_set", set_.fixed_tensor().clone());
}

torch::Tensor SetModelImpl::elements(const torch::Tensor& state, const torch::Device& device) {
  if (set_.is_dynamic()) return set_.for_batch(state, device);
  return fixed_buffer_.to(device).unsqueeze(0).expand({state.size(0), set_.size(), set_.horizon(), 2});
}

CoverNetImpl::CoverNetImpl(const ModelConfig& config, ModelTrajectorySet set)
    : SetModelImpl(config, std::move(set), /*fc2_outputs_per_element=*/1) {}

ModelOutput CoverNetImpl::forward(const torch::Tensor& images, const torch::Tensor& state) {
  const torch::Tensor logits = head(images, state);  // no ReLU: logits may be negative
  ModelOutput out;
  out.raw = logits;
  out.probabilities = torch::softmax(logits, 1);
  out.modes = elements(state, logits.device());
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
  out.raw = y.narrow(1, k * t * 2, k);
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
  if (config.kind == "mtp") return std::make_shared<MtpImpl>(config);
  if (config.num_modes > 0 && set.size() < config.num_modes) {
    throw InputError("model config: num_modes " + std::to_string(config.num_modes) + " but the set holds " +
                     std::to_string(set.size()));
  }
  if (config.num_modes > 0 && set.size() > config.num_modes) set = set.prefix(config.num_modes);
  if (config.kind == "covernet") return std::make_shared<CoverNetImpl>(config, std::move(set));
  return std::make_shared<MultiPathImpl>(config, std::move(set));
}

std::shared_ptr<TrajectoryModelImpl> make_model(const ModelConfig& config) {
  if (const std::string problem = config.validate(); !problem.empty()) throw InputError("model config: " + problem);
  if (config.kind == "mtp") return std::make_shared<MtpImpl>(config);
  return make_model_with_set(config, ModelTrajectorySet::load(config.trajectory_set,
                                                     static_cast<std::size_t>(config.horizon_points),
                                                     static_cast<std::size_t>(config.num_modes)));
}

}  // namespace covernet::model
