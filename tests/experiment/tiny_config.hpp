#pragma once
// The tiny study the experiment tests run: a synthetic world of three scenes (one each of
// train, train_val for model selection, and val), a coarse
// control grid (so the dynamic sets take milliseconds), 30 val samples, both physics
// baselines and, in a build with libtorch, a tiny CoverNet trained for one epoch.

#include <nlohmann/json.hpp>

namespace covernet::testing {

inline nlohmann::json tiny_experiment_config(bool with_learned) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "name": "tiny",
    "data": {"source": "synth", "scenes": 3, "seed": 1},
    "sets": {"fixed_epsilons_m": [4, 8], "fixed_sizes": [8], "dynamic_epsilons_m": [4],
             "hybrid_epsilons_m": [4], "curve_epsilons_m": [4, 8], "coverage_epsilons_m": [2, 4],
             "picture_speeds_mps": [8], "control_grid": "lat=-2:2:1,lon=-2:2:1"},
    "training": {"model": {"backbone": "tiny"}, "raster": {"resolution_m": 1.0},
                 "optimizer": {"name": "adam", "lr": 0.001}, "epochs": 1, "batch_size": 8,
                 "threads": 2, "loader_threads": 1,
                 "data": {"max_train_samples": 24, "max_val_samples": 8}},
    "models": [{"name": "cv", "kind": "constant_velocity_heading", "label": "Const. vel. & yaw"},
               {"name": "oracle", "kind": "physics_oracle", "label": "Physics oracle"}],
    "evaluation": {"max_samples": 30, "hit_k_max": 10, "examples": 2}})");
  if (with_learned) {
    j["models"].push_back({{"name", "covernet_eps8"}, {"kind", "covernet"}, {"set", "fixed_eps8"}});
  }
  return j;
}

}  // namespace covernet::testing
