#pragma once
// The learned predictors of paper §3-4 behind one interface: CoverNet (classification
// over a trajectory set), MTP (M regressed modes) and MultiPath (anchors + residuals).
// Each takes an input raster and the agent state and returns modes in the agent frame
// (+x right, +y ahead, metres) with a probability each. libtorch stays inside model/
// and train/.

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

namespace covernet::model {

// What a model is, as read from the "model" object of a training config.
struct ModelConfig {
  std::string kind = "covernet";     // "covernet" | "mtp" | "multipath"
  std::string backbone = "resnet18"; // "resnet18" | "resnet34" | "resnet50" (| small test nets)
  std::filesystem::path backbone_weights;  // optional ImageNet weights the user supplies
  int input_rows = 500, input_cols = 500;  // raster size the model is built for
  // covernet: the set (fixed .npy/.pkl, or dynamic/hybrid set JSON); multipath: anchors.
  std::filesystem::path trajectory_set;
  std::string matching = "mean";  // closest element by "mean" | "max" | "rms" point-wise L2
  int num_modes = 0;              // mtp: 1, 3, 16, 64; multipath: number of anchors
  bool dynamic_anchors = false;   // multipath with a dynamic set expanded at the agent's state
  double regression_weight = 1.0; // alpha of MTP / MultiPath
  double mtp_angle_threshold_deg = 5.0;
  int horizon_points = 12;

  // Empty when valid, else what is wrong, naming the field and its value.
  std::string validate() const;
};

// Strict: unknown keys, wrong types and invalid values are InputErrors naming
// `where`.field. Missing keys keep the defaults above. Paths are taken as written.
ModelConfig parse_model_config(const nlohmann::json& j, const std::string& where);
nlohmann::json to_json(const ModelConfig& config);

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
