#pragma once
// The "augmentation" object of a training config (docs/training.md "Augmentation"): what
// the training loader changes in each training sample before the step (train/augmentation.hpp).
// Every option is off by default, and only the fitted split is ever augmented: never the
// selection split, an evaluation or a prediction.
//
// Frame honesty: the rigid transform moves the raster and the future together, so a
// future point drawn on the augmented raster lands on the same map pixel as on the
// original one. Agent frame: +x right, +y ahead, metres; a positive rotation is
// counter-clockwise seen from above.

#include <string>

#include <nlohmann/json.hpp>

#include "covernet/config/json_reader.hpp"

namespace covernet::config {

struct AugmentationConfig {
  // A rigid transform of the agent frame per sample, with probability transform_probability:
  // a rotation drawn uniformly from [-max_rotation_deg, max_rotation_deg] about the agent's
  // position, then a shift drawn uniformly from [-max, max] along each axis.
  double max_rotation_deg = 0.0;          // [0, 180]
  double max_shift_lateral_m = 0.0;       // along +x (right), >= 0
  double max_shift_longitudinal_m = 0.0;  // along +y (ahead), >= 0
  double transform_probability = 1.0;     // [0, 1]; 1: every sample, once a range above is set
  // The sample's raster drawn without the agents' faded history (raster.history_s = 0), as
  // for agents just detected; [0, 1].
  double history_dropout = 0.0;
  // The model's state with acceleration and heading change rate unknown (0, flag 0), as
  // for an agent with one previous annotation; speed kept; [0, 1].
  double state_dropout = 0.0;

  friend bool operator==(const AugmentationConfig&, const AugmentationConfig&) = default;

  // Whether any sample can change: a transform range with transform_probability > 0, or a
  // dropout > 0.
  bool any() const;
  bool transforms() const;  // a range > 0 and transform_probability > 0
  // Empty when valid, else "augmentation.<field> = <value>: <rule>".
  std::string validate() const;
};

// The fields of `reader`'s object laid over `config` (absent keys keep its values).
// Strict (json_reader.hpp); does not validate.
void read_augmentation_fields(ObjectReader& reader, AugmentationConfig& config);
nlohmann::json to_json(const AugmentationConfig& config);

}  // namespace covernet::config
