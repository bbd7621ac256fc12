#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "covernet/train/trainer.hpp"
#include "fixed_model.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

using testing::FixedModelImpl;

TEST(LearnedPredictor, RanksKeepsTopAndConvertsToTheGlobalFrame) {
  auto model = std::make_shared<FixedModelImpl>();
  model->train();
  RenderFn render = [](const data::AgentSample&, std::span<std::uint8_t> rgb) { rgb[0] = 255; };
  const auto predictor = make_learned_predictor(model, render, 4, 4, 2, "fixed");
  EXPECT_EQ(predictor->name(), "fixed");

  data::AgentSample east, north;
  east.instance_token = "i1";
  east.sample_token = "s1";
  east.translation = {10.0, 20.0, 0.0};
  east.rotation = {1.0, 0.0, 0.0, 0.0};  // yaw 0: heading east (+x global)
  east.speed_mps = 2.0;
  north = east;
  north.instance_token = "i2";
  north.translation = {-5.0, 3.0, 0.0};
  north.rotation = {std::cos(std::numbers::pi / 4), 0.0, 0.0, std::sin(std::numbers::pi / 4)};  // yaw pi/2
  north.speed_mps.reset();  // unknown speed: state 0

  const std::vector<data::AgentSample> samples = {east, north};
  const auto predictions = predictor->predict_batch(samples);
  ASSERT_EQ(predictions.size(), 2u);
  EXPECT_FALSE(model->saw_training);  // eval mode ...
  EXPECT_FALSE(model->saw_grad);      // ... without gradients
  EXPECT_TRUE(model->is_training());  // and the caller's mode is restored

  // Most probable first: modes 1 (0.5) and 2 (0.3), renormalised to 5/8 and 3/8.
  for (const auto& p : predictions) {
    ASSERT_EQ(p.num_modes(), 2u);
    EXPECT_NEAR(p.probabilities[0], 0.625, 1e-6);
    EXPECT_NEAR(p.probabilities[1], 0.375, 1e-6);
    ASSERT_EQ(p.num_timesteps(), 2u);
  }
  EXPECT_EQ(predictions[0].token(), "i1_s1");
  // East-facing agent at (10, 20): ahead (+y local) is +x global, right (+x local) is -y.
  // Mode 1, t = 0: local (1 + 1, 1 + 2) = (2, 3) -> global (13, 18).
  EXPECT_NEAR(predictions[0].modes[0][0].x, 13.0, 1e-5);
  EXPECT_NEAR(predictions[0].modes[0][0].y, 18.0, 1e-5);
  // Mode 2, t = 1: local (3, 4) -> global (14, 17).
  EXPECT_NEAR(predictions[0].modes[1][1].x, 14.0, 1e-5);
  EXPECT_NEAR(predictions[0].modes[1][1].y, 17.0, 1e-5);
  // North-facing agent at (-5, 3): ahead is +y global, right is +x. Mode 1, t = 0:
  // local (2, 1 + 0) -> global (-3, 4).
  EXPECT_NEAR(predictions[1].modes[0][0].x, -3.0, 1e-5);
  EXPECT_NEAR(predictions[1].modes[0][0].y, 4.0, 1e-5);

  // predict() of one sample is the batch of one.
  const auto single = predictor->predict(north);
  EXPECT_EQ(single.modes, predictions[1].modes);
  EXPECT_EQ(single.probabilities, predictions[1].probabilities);
}

TEST(LearnedPredictor, KeepsAllModesWhenTopExceedsThem) {
  auto model = std::make_shared<FixedModelImpl>();
  const auto predictor =
      make_learned_predictor(model, [](const data::AgentSample&, std::span<std::uint8_t>) {}, 2, 2, 25, "fixed");
  data::AgentSample s;
  s.instance_token = "a";
  s.sample_token = "b";
  const auto p = predictor->predict(s);
  ASSERT_EQ(p.num_modes(), 3u);
  EXPECT_NEAR(p.probabilities[0], 0.5, 1e-6);
  EXPECT_NEAR(p.probabilities[1], 0.3, 1e-6);
  EXPECT_NEAR(p.probabilities[2], 0.2, 1e-6);
  predict::validate(p, {.max_modes = 25, .timesteps = 2});
}

}  // namespace
}  // namespace covernet::train
