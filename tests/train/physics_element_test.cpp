// A CoverNet with the physics element (docs/models.md "The physics element") end to end:
// trained a step, checkpointed, loaded by InferenceModel and by the learned Predictor,
// each of which gives the constant-velocity-and-heading trajectory among its modes.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../support/test_paths.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/model/models.hpp"
#include "covernet/predict/physics.hpp"
#include "covernet/train/inference.hpp"
#include "covernet/train/trainer.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

// How far `mode` is from `target`, the largest point-wise coordinate difference.
template <typename A, typename B>
double max_difference(const A& mode, const B& target) {
  double d = mode.size() == target.size() ? 0.0 : INFINITY;
  for (std::size_t t = 0; t < mode.size() && t < target.size(); ++t) {
    d = std::max({d, std::abs(mode[t].x - target[t].x), std::abs(mode[t].y - target[t].y)});
  }
  return d;
}

TEST(PhysicsElement, CoverNetWithItTrainsCheckpointsAndPredicts) {
  const auto dir = testing::temp_dir("physics_element_train");
  // Three lines, x = -3, 0, 3, y = t + 1 (12 points).
  std::vector<float> set;
  for (int k = 0; k < 3; ++k) {
    for (int t = 0; t < testing::kTinyHorizon; ++t) set.push_back(3.0f * static_cast<float>(k - 1)), set.push_back(t + 1.0f);
  }
  io::write_npy(dir / "set.npy", {3, static_cast<std::size_t>(testing::kTinyHorizon), 2}, set);
  TrainConfig c = testing::tiny_config();
  c.model.kind = config::ModelKind::kCoverNet;
  c.model.num_modes = 0;
  c.model.backbone = config::Backbone::kTiny;
  c.model.trajectory_set = dir / "set.npy";
  c.model.physics_element = config::PhysicsElement::kConstantVelocityHeading;
  c.epochs = 1;
  const TrainInputs in = testing::tiny_inputs(8, 11);
  set_compute_threads(1);
  RunOptions options;
  options.show_progress = false;
  const TrainResult trained = train_on(c, in, dir / "run", options);

  // The checkpoint rebuilds the model with the element: K + 1 = 4 modes.
  const LoadedModel loaded = load_checkpoint_model(trained.best_checkpoint);
  EXPECT_EQ(loaded.config.model.physics_element, config::PhysicsElement::kConstantVelocityHeading);
  EXPECT_EQ(dynamic_cast<model::CoverNetImpl&>(*loaded.model).num_modes(), 4);

  auto samples = testing::synthetic_samples(3, 99);
  samples[2].speed_mps = std::nullopt;  // unknown speed: the element stays at the origin
  std::vector<std::vector<std::uint8_t>> rasters;
  std::vector<AgentInput> agents;
  for (const auto& s : samples) {
    rasters.emplace_back(static_cast<std::size_t>(testing::kTinyRows) * testing::kTinyCols * 3, 0);
    testing::synthetic_render(s, rasters.back());
  }
  for (std::size_t i = 0; i < samples.size(); ++i) agents.push_back({rasters[i], data::model_input_kinematics(samples[i])});

  const InferenceModel inference = InferenceModel::load(trained.best_checkpoint, "cpu");
  EXPECT_EQ(inference.kind(), "covernet");
  const std::vector<AgentModes> local = inference.predict_batch(agents, 25);
  const auto predictor = make_learned_predictor(loaded.model, testing::synthetic_render, testing::kTinyRows,
                                                testing::kTinyCols, 25, "covernet");
  const std::vector<predict::Prediction> global = predictor->predict_batch(samples);
  const predict::ConstantVelocityHeading baseline;
  ASSERT_EQ(local.size(), 3u);
  ASSERT_EQ(global.size(), 3u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ASSERT_EQ(local[i].modes.size(), 4u) << i;
    ASSERT_EQ(global[i].modes.size(), 4u) << i;
    // Agent frame: some mode is (0, v t) at t = 0.5 .. 6 s.
    const double v = samples[i].speed_mps.value_or(0.0);
    std::vector<geometry::Vec2> straight;
    for (int t = 1; t <= testing::kTinyHorizon; ++t) straight.push_back({0.0, v * 0.5 * t});
    double best_local = INFINITY, best_global = INFINITY;
    for (const auto& m : local[i].modes) best_local = std::min(best_local, max_difference(m, straight));
    // Global frame: some mode is the baseline's own prediction.
    const auto cv = baseline.predict(samples[i]).modes.at(0);
    for (const auto& m : global[i].modes) best_global = std::min(best_global, max_difference(m, cv));
    EXPECT_LT(best_local, 1e-5) << i;
    EXPECT_LT(best_global, 1e-4) << i;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::train
