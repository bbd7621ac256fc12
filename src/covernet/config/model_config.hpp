#pragma once
// What a learned model is: the "model" object of a training config (docs/training.md).
// Torch-free, so that configs load and validate (and typos fail) in any build, in well
// under a second, before any training starts; model/ builds the network from it.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "covernet/config/json_reader.hpp"
#include "covernet/config/kinds.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::config {

struct ModelConfig {
  ModelKind kind = ModelKind::kCoverNet;
  Backbone backbone = Backbone::kResNet18;
  std::filesystem::path backbone_weights;  // optional ImageNet weights the user supplies
  int input_rows = 500, input_cols = 500;  // raster size the model is built for
  // covernet: the set (fixed .npy/.pkl, or dynamic/hybrid set JSON); multipath: anchors.
  std::filesystem::path trajectory_set;
  // The ground-truth set element: closest by mean | max | rms point-wise L2.
  trajset::Metric matching = trajset::Metric::kMean;
  int num_modes = 0;              // mtp: 1, 3, 16, 64; multipath: number of anchors
  bool dynamic_anchors = false;   // multipath with a dynamic set expanded at the agent's state
  double regression_weight = 1.0; // alpha of MTP / MultiPath
  double mtp_angle_threshold_deg = 5.0;
  int horizon_points = 12;
  // covernet only: one more, state-dependent set element (model/models.hpp, docs/models.md
  // "The physics element"): the constant-velocity-and-heading trajectory at the agent's
  // speed, as the constant_velocity_heading baseline predicts it, always among the modes.
  PhysicsElement physics_element = PhysicsElement::kNone;

  // Empty when valid, else "<field> = <value>: <rule>" (or what is wrong, naming the field).
  std::string validate() const;
};

// The fields of `reader`'s object laid over `config` (absent keys keep its values).
// Strict (json_reader.hpp); does not validate.
void read_model_fields(ObjectReader& reader, ModelConfig& config);

// A whole "model" object: defaults, the fields of `j`, validate(). InputErrors read
// "<where>: <path>.<field>: ...".
ModelConfig parse_model_config(const nlohmann::json& j, const std::string& where, const std::string& path = "model");
nlohmann::json to_json(const ModelConfig& config);

}  // namespace covernet::config
