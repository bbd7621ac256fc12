#include "covernet/config/augmentation_config.hpp"

#include <cmath>
#include <cstdio>

namespace covernet::config {

namespace {

std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string bad(const char* field, double value, const char* rule) {
  return std::string("augmentation.") + field + " = " + number_text(value) + ": " + rule;
}

bool in_unit_interval(double p) { return p >= 0.0 && p <= 1.0; }

}  // namespace

bool AugmentationConfig::transforms() const {
  return transform_probability > 0.0 &&
         (max_rotation_deg > 0.0 || max_shift_lateral_m > 0.0 || max_shift_longitudinal_m > 0.0);
}

bool AugmentationConfig::any() const { return transforms() || history_dropout > 0.0 || state_dropout > 0.0; }

std::string AugmentationConfig::validate() const {
  // The reader refuses non-finite numbers; these checks also hold for configs built in code.
  if (!(max_rotation_deg >= 0.0 && max_rotation_deg <= 180.0)) {
    return bad("max_rotation_deg", max_rotation_deg, "must be in [0, 180] (degrees either way)");
  }
  if (!(max_shift_lateral_m >= 0.0) || !std::isfinite(max_shift_lateral_m)) {
    return bad("max_shift_lateral_m", max_shift_lateral_m, "must be >= 0 (metres either way)");
  }
  if (!(max_shift_longitudinal_m >= 0.0) || !std::isfinite(max_shift_longitudinal_m)) {
    return bad("max_shift_longitudinal_m", max_shift_longitudinal_m, "must be >= 0 (metres either way)");
  }
  if (!in_unit_interval(transform_probability)) {
    return bad("transform_probability", transform_probability, "must be in [0, 1] (a probability)");
  }
  if (!in_unit_interval(history_dropout)) {
    return bad("history_dropout", history_dropout, "must be in [0, 1] (a probability)");
  }
  if (!in_unit_interval(state_dropout)) return bad("state_dropout", state_dropout, "must be in [0, 1] (a probability)");
  return "";
}

void read_augmentation_fields(ObjectReader& r, AugmentationConfig& a) {
  r.number("max_rotation_deg", a.max_rotation_deg);
  r.number("max_shift_lateral_m", a.max_shift_lateral_m);
  r.number("max_shift_longitudinal_m", a.max_shift_longitudinal_m);
  r.number("transform_probability", a.transform_probability);
  r.number("history_dropout", a.history_dropout);
  r.number("state_dropout", a.state_dropout);
}

nlohmann::json to_json(const AugmentationConfig& a) {
  return {{"max_rotation_deg", a.max_rotation_deg},
          {"max_shift_lateral_m", a.max_shift_lateral_m},
          {"max_shift_longitudinal_m", a.max_shift_longitudinal_m},
          {"transform_probability", a.transform_probability},
          {"history_dropout", a.history_dropout},
          {"state_dropout", a.state_dropout}};
}

}  // namespace covernet::config
