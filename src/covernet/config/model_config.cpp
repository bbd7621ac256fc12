#include "covernet/config/model_config.hpp"

#include <cctype>
#include <cmath>

namespace covernet::config {

namespace {

bool is_json(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ".json";
}

// The set-dependent rules: which kinds take a set, and whether it is dynamic.
std::string validate_set_fields(const ModelConfig& c) {
  const std::string kind(name(c.kind));
  if (c.kind == ModelKind::kMtp) {
    if (c.num_modes < 1) return "num_modes: mtp needs at least 1 mode (1, 3, 16 or 64 in the paper)";
    if (!c.trajectory_set.empty()) return "trajectory_set: mtp takes no trajectory set";
    if (c.dynamic_anchors) return "dynamic_anchors: is for multipath only";
    if (c.physics_element != PhysicsElement::kNone) {
      return "physics_element = " + std::string(name(c.physics_element)) + ": is for covernet only (mtp takes \"none\")";
    }
    return "";
  }
  if (c.trajectory_set.empty()) return "trajectory_set: " + kind + " needs a set (.npy, .pkl or dynamic/hybrid .json)";
  if (c.kind != ModelKind::kCoverNet && c.physics_element != PhysicsElement::kNone) {
    return "physics_element = " + std::string(name(c.physics_element)) + ": is for covernet only (" + kind +
           " takes \"none\")";
  }
  if (c.kind == ModelKind::kCoverNet && c.dynamic_anchors) {
    return "dynamic_anchors: is for multipath; a CoverNet set is dynamic when trajectory_set is a .json file";
  }
  if (c.kind == ModelKind::kMultiPath && c.dynamic_anchors != is_json(c.trajectory_set)) {
    return c.dynamic_anchors ? "dynamic_anchors: true needs a dynamic set .json as trajectory_set"
                             : "trajectory_set: a .json (dynamic set) needs dynamic_anchors: true";
  }
  return "";
}

}  // namespace

std::string ModelConfig::validate() const {
  if (input_rows < 8 || input_rows > 4096 || input_cols < 8 || input_cols > 4096) {
    return "input_rows/input_cols = " + std::to_string(input_rows) + " x " + std::to_string(input_cols) +
           ": must be in 8 .. 4096";
  }
  if (horizon_points < 1 || horizon_points > 1000) {
    return "horizon_points = " + std::to_string(horizon_points) + ": must be in 1 .. 1000";
  }
  if (!std::isfinite(regression_weight) || regression_weight < 0.0) {
    return "regression_weight = " + std::to_string(regression_weight) + ": must be finite and >= 0";
  }
  if (!(mtp_angle_threshold_deg >= 0.0 && mtp_angle_threshold_deg <= 180.0)) {
    return "mtp_angle_threshold_deg = " + std::to_string(mtp_angle_threshold_deg) + ": must be in 0 .. 180";
  }
  if (num_modes < 0 || num_modes > 100000) {
    return "num_modes = " + std::to_string(num_modes) + ": must be in 0 .. 100000";
  }
  return validate_set_fields(*this);
}

void read_model_fields(ObjectReader& r, ModelConfig& c) {
  r.enumeration("kind", c.kind);
  r.enumeration("backbone", c.backbone);
  r.path("backbone_weights", c.backbone_weights);
  r.integer("input_rows", c.input_rows);
  r.integer("input_cols", c.input_cols);
  r.path("trajectory_set", c.trajectory_set);
  std::string matching = trajset::metric_name(c.matching);
  r.string("matching", matching);
  const auto metric = trajset::parse_metric(matching);
  if (!metric) r.fail("matching", "'" + io::cut_for_message(matching) + "' is not one of mean, max, rms");
  c.matching = *metric;
  r.integer("num_modes", c.num_modes);
  r.boolean("dynamic_anchors", c.dynamic_anchors);
  r.number("regression_weight", c.regression_weight);
  r.number("mtp_angle_threshold_deg", c.mtp_angle_threshold_deg);
  r.integer("horizon_points", c.horizon_points);
  r.enumeration("physics_element", c.physics_element);
}

ModelConfig parse_model_config(const nlohmann::json& j, const std::string& where, const std::string& path) {
  ObjectReader r(j, where, path);
  ModelConfig c;
  read_model_fields(r, c);
  r.finish();
  if (const std::string problem = c.validate(); !problem.empty()) r.fail("", problem);
  return c;
}

nlohmann::json to_json(const ModelConfig& c) {
  nlohmann::json j = {{"kind", name(c.kind)},
                      {"backbone", name(c.backbone)},
                      {"backbone_weights", c.backbone_weights.string()},
                      {"input_rows", c.input_rows},
                      {"input_cols", c.input_cols},
                      {"trajectory_set", c.trajectory_set.string()},
                      {"matching", trajset::metric_name(c.matching)},
                      {"num_modes", c.num_modes},
                      {"dynamic_anchors", c.dynamic_anchors},
                      {"regression_weight", c.regression_weight},
                      {"mtp_angle_threshold_deg", c.mtp_angle_threshold_deg},
                      {"horizon_points", c.horizon_points}};
  // Written only when on, so that a config without it keeps the JSON (and the experiment's
  // stage hashes) it had before the field existed; absent reads as none.
  if (c.physics_element != PhysicsElement::kNone) j["physics_element"] = name(c.physics_element);
  return j;
}

}  // namespace covernet::config
