#include "covernet/train/inference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/geometry/frames.hpp"
#include "covernet/model/model_inputs.hpp"
#include "covernet/train/trainer.hpp"
#include "fixed_model.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

// 4 x 4 rasters: 1 m/px, 3 m ahead, 1 behind, 2 to each side.
raster::RasterOptions four_by_four() {
  raster::RasterOptions r;
  r.resolution_m_per_px = 1.0;
  r.ahead_m = 3;
  r.behind_m = 1;
  r.left_m = 2;
  r.right_m = 2;
  return r;
}

using testing::FixedModelImpl;

data::ModelKinematics moving_at(float speed) {
  data::ModelKinematics k;
  k.speed_mps = speed;
  k.speed_valid = 1.0f;
  return k;
}

TEST(InferenceModel, RanksKeepsTopAndRenormalisesInTheAgentFrame) {
  auto model = std::make_shared<FixedModelImpl>();
  model->train();
  const InferenceModel inference = make_inference_model(model, four_by_four());
  EXPECT_EQ(inference.rows(), 4);
  EXPECT_EQ(inference.cols(), 4);
  EXPECT_EQ(inference.kind(), "mtp");
  EXPECT_EQ(inference.horizon(), 2);
  EXPECT_EQ(inference.device(), "cpu");

  std::vector<std::uint8_t> red(4 * 4 * 3, 0), black(4 * 4 * 3, 0);
  red[0] = 255;
  const std::vector<AgentInput> agents = {{red, moving_at(2.0f)}, {black, {}}};
  const std::vector<AgentModes> out = inference.predict_batch(agents, 2);
  EXPECT_FALSE(model->saw_training);  // eval mode, for good ...
  EXPECT_FALSE(model->saw_grad);      // ... and no gradients
  ASSERT_EQ(out.size(), 2u);
  for (const AgentModes& a : out) {
    // Modes 1 (0.5) and 2 (0.3), renormalised: 5/8 and 3/8.
    ASSERT_EQ(a.modes.size(), 2u);
    ASSERT_EQ(a.probabilities.size(), 2u);
    EXPECT_NEAR(a.probabilities[0], 0.625, 1e-7);
    EXPECT_NEAR(a.probabilities[1], 0.375, 1e-7);
    ASSERT_EQ(a.modes[0].size(), 2u);
  }
  // Agent 0, mode 1, t = 0: (1 + 1, 1 + 2); mode 2, t = 1: (2 + 1, 2 + 2). Agent frame:
  // nothing is rotated.
  EXPECT_DOUBLE_EQ(out[0].modes[0][0].x, 2.0);
  EXPECT_DOUBLE_EQ(out[0].modes[0][0].y, 3.0);
  EXPECT_DOUBLE_EQ(out[0].modes[1][1].x, 3.0);
  EXPECT_DOUBLE_EQ(out[0].modes[1][1].y, 4.0);
  // Agent 1: black raster, unknown speed (0 with flag 0): mode 1, t = 0 is (1, 1).
  EXPECT_DOUBLE_EQ(out[1].modes[0][0].x, 1.0);
  EXPECT_DOUBLE_EQ(out[1].modes[0][0].y, 1.0);

  // predict() is the batch of one; top beyond the modes keeps all three.
  const AgentModes single = inference.predict(agents[1], 2);
  EXPECT_EQ(single.modes, out[1].modes);
  EXPECT_EQ(single.probabilities, out[1].probabilities);
  const AgentModes all = inference.predict(agents[0], 25);
  ASSERT_EQ(all.modes.size(), 3u);
  EXPECT_NEAR(all.probabilities[2], 0.2, 1e-7);
  EXPECT_DOUBLE_EQ(all.modes[2][0].x, 1.0);  // mode 0: (0 + 1, 1 + 2)
}

TEST(InferenceModel, RefusesBadInputNamingTheAgent) {
  const InferenceModel inference = make_inference_model(std::make_shared<FixedModelImpl>(), four_by_four());
  std::vector<std::uint8_t> ok(4 * 4 * 3, 0), short_raster(4 * 4 * 3 - 1, 0);
  const std::vector<AgentInput> wrong_size = {{ok, {}}, {short_raster, {}}};
  try {
    inference.predict_batch(wrong_size);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("agent 1: the raster has 47 bytes; the model takes 4 x 4 x 3 = 48"),
              std::string::npos)
        << e.what();
  }
  data::ModelKinematics nan_speed = moving_at(std::nanf(""));
  const std::vector<AgentInput> nan_state = {{ok, {}}, {ok, nan_speed}};
  try {
    inference.predict_batch(nan_state);
    FAIL() << "no error";
  } catch (const InputError& e) {
    // The model's own check names the row, which is the agent's index.
    EXPECT_NE(std::string(e.what()).find("predict_batch: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("row 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(inference.predict({ok, {}}, 0), InputError);
  // A raster the model does not take is refused when the model is wrapped.
  raster::RasterOptions wide = four_by_four();
  wide.left_m = 3;
  EXPECT_THROW(make_inference_model(std::make_shared<FixedModelImpl>(), wide), InputError);
}

TEST(InferenceModel, ConcurrentCallsGiveTheSequentialAnswers) {
  const InferenceModel inference = make_inference_model(std::make_shared<FixedModelImpl>(), four_by_four());
  std::vector<std::vector<std::uint8_t>> rasters(8, std::vector<std::uint8_t>(48, 0));
  std::vector<AgentModes> expected;
  for (int i = 0; i < 8; ++i) {
    rasters[i][0] = static_cast<std::uint8_t>(30 * i);
    expected.push_back(inference.predict({rasters[i], moving_at(0.5f * i)}));
  }
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int w = 0; w < 4; ++w) {
    threads.emplace_back([&, w] {
      for (int round = 0; round < 10; ++round) {
        for (int i = 0; i < 8; ++i) {
          const AgentModes got = inference.predict({rasters[i], moving_at(0.5f * i)});
          if (got.modes != expected[i].modes || got.probabilities != expected[i].probabilities) ++mismatches[w];
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

TEST(InferenceModel, LoadsATrainedCheckpointAndAgreesWithTheLearnedPredictor) {
  // A real model (MTP on the tiny backbone, built by model::make_model from the
  // checkpoint's own config) trained briefly on the synthetic samples.
  TrainConfig c = testing::tiny_config();
  c.model.backbone = config::Backbone::kTiny;
  c.epochs = 1;
  const TrainInputs in = testing::tiny_inputs(8, 11);
  set_compute_threads(1);
  RunOptions options;
  options.show_progress = false;
  const auto dir = testing::temp_dir("inference_load");
  const TrainResult trained = train_on(c, in, dir, options);

  const InferenceModel inference = InferenceModel::load(trained.best_checkpoint, "cpu");
  EXPECT_EQ(inference.rows(), testing::kTinyRows);
  EXPECT_EQ(inference.cols(), testing::kTinyCols);
  EXPECT_EQ(inference.raster_options().resolution_m_per_px, 1.0);
  EXPECT_EQ(inference.kind(), "mtp");
  EXPECT_EQ(inference.horizon(), testing::kTinyHorizon);

  // The same checkpoint through the nuScenes-side predictor (global frame): our agent-frame
  // modes, taken to the global frame, are its modes.
  const LoadedModel loaded = load_checkpoint_model(trained.best_checkpoint);
  const auto predictor = make_learned_predictor(loaded.model, testing::synthetic_render, testing::kTinyRows,
                                                testing::kTinyCols, 2, "mtp");
  const auto samples = testing::synthetic_samples(4, 99);
  std::vector<std::vector<std::uint8_t>> rasters;
  std::vector<AgentInput> agents;
  for (const auto& s : samples) {
    rasters.emplace_back(static_cast<std::size_t>(testing::kTinyRows) * testing::kTinyCols * 3, 0);
    testing::synthetic_render(s, rasters.back());
  }
  for (std::size_t i = 0; i < samples.size(); ++i) agents.push_back({rasters[i], data::model_input_kinematics(samples[i])});
  const std::vector<AgentModes> local = inference.predict_batch(agents, 2);
  const std::vector<predict::Prediction> global = predictor->predict_batch(samples);
  ASSERT_EQ(local.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ASSERT_EQ(local[i].modes.size(), 2u);
    EXPECT_EQ(local[i].probabilities, global[i].probabilities);
    const geometry::AgentFrame frame(samples[i].position(), samples[i].rotation);
    for (std::size_t m = 0; m < 2; ++m) {
      const auto back = frame.to_global(local[i].modes[m]);
      ASSERT_EQ(back.size(), static_cast<std::size_t>(testing::kTinyHorizon));
      for (std::size_t t = 0; t < back.size(); ++t) {
        EXPECT_NEAR(back[t].x, global[i].modes[m][t].x, 1e-9);
        EXPECT_NEAR(back[t].y, global[i].modes[m][t].y, 1e-9);
      }
    }
  }
}

TEST(InferenceModel, LoadRefusesAMissingFileAndAnAbsentDevice) {
  const auto missing = testing::temp_dir("inference_missing") / "best.pt";
  try {
    InferenceModel::load(missing, "cpu");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  if (!torch::cuda::is_available()) {
    EXPECT_THROW(InferenceModel::load(missing, "cuda"), InputError);
  }
}

}  // namespace
}  // namespace covernet::train
