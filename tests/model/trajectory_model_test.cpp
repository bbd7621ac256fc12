#include "covernet/model/trajectory_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/model/matching.hpp"
#include "covernet/model/models.hpp"
#include "covernet/model/state_dict.hpp"
#include "covernet/trajset/set_file.hpp"

namespace covernet::model {
namespace {

constexpr int kT = 3;  // tiny horizon for the tiny sets

// Element k: x = k - 2 for all points, y = t + 1 (K = 5, T = 3): five parallel lines.
trajset::TrajectorySet parallel_lines(std::size_t k_count = 5) {
  std::vector<float> v;
  for (std::size_t k = 0; k < k_count; ++k) {
    for (int t = 0; t < kT; ++t) v.push_back(static_cast<float>(k) - 2.0f), v.push_back(static_cast<float>(t + 1));
  }
  return trajset::TrajectorySet(k_count, kT, v);
}

ModelConfig tiny_config(const std::string& kind) {
  ModelConfig c;
  c.kind = *config::parse<ModelKind>(kind);
  c.backbone = config::Backbone::kTiny;
  c.input_rows = c.input_cols = 32;
  c.horizon_points = kT;
  if (kind == "mtp") c.num_modes = 3;
  else c.trajectory_set = "in-memory.npy";
  return c;
}

torch::Tensor known_state(std::int64_t batch) {
  auto s = torch::zeros({batch, kStateDim});
  for (std::int64_t b = 0; b < batch; ++b) s[b][0] = 1.0f + static_cast<float>(b), s[b][3] = 1.0f;
  return s;
}

// fc2 := 0 weights and the given bias, so the head's output is known exactly.
void set_fc2(TrajectoryModelImpl& model, const torch::Tensor& bias) {
  auto& trunk = dynamic_cast<TrunkModelImpl&>(model);
  torch::NoGradGuard no_grad;
  trunk.fc2()->weight.zero_();
  ASSERT_EQ(trunk.fc2()->bias.sizes(), bias.sizes());
  trunk.fc2()->bias.copy_(bias);
}

// ---------------------------------------------------------------- shapes

TEST(Models, OutputShapesAndProbabilitiesForEveryKind) {
  torch::manual_seed(0);
  const auto images = torch::rand({2, 3, 32, 32});
  const auto state = known_state(2);
  struct Case {
    std::string kind;
    std::int64_t modes;
  };
  for (const Case& c : {Case{"covernet", 5}, Case{"mtp", 3}, Case{"multipath", 5}}) {
    auto model = make_model_with_set(tiny_config(c.kind), ModelTrajectorySet::fixed(parallel_lines()));
    const ModelOutput out = model->forward(images, state);
    EXPECT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{2, c.modes, kT, 2})) << c.kind;
    EXPECT_EQ(out.probabilities.sizes().vec(), (std::vector<std::int64_t>{2, c.modes})) << c.kind;
    EXPECT_EQ(out.raw.sizes().vec(), (std::vector<std::int64_t>{2, c.modes})) << c.kind;
    EXPECT_TRUE(torch::allclose(out.probabilities.sum(1), torch::ones({2}), 1e-6, 1e-6)) << c.kind;
    EXPECT_GE(out.probabilities.min().item<float>(), 0.0f);
    const auto loss = model->loss(out, state, torch::rand({2, kT, 2}));
    EXPECT_EQ(loss.dim(), 0);
    EXPECT_TRUE(std::isfinite(loss.item<float>()));
    EXPECT_TRUE(loss.requires_grad()) << c.kind;
  }
}

TEST(Models, ResNetBackbonesBuildAndRun) {
  torch::manual_seed(1);
  for (const char* backbone : {"resnet18", "resnet34", "resnet50"}) {
    ModelConfig c = tiny_config("covernet");
    c.backbone = *config::parse<config::Backbone>(backbone);
    c.input_rows = c.input_cols = 64;
    auto model = make_model_with_set(c, ModelTrajectorySet::fixed(parallel_lines()));
    model->eval();
    torch::NoGradGuard no_grad;
    const auto out = model->forward(torch::rand({1, 3, 64, 64}), known_state(1));
    EXPECT_EQ(out.probabilities.sizes().vec(), (std::vector<std::int64_t>{1, 5})) << backbone;
    EXPECT_NEAR(out.probabilities.sum().item<float>(), 1.0f, 1e-6) << backbone;
    const std::int64_t features = std::string(backbone) == "resnet50" ? 2048 : 512;
    auto& trunk = dynamic_cast<TrunkModelImpl&>(*model);
    EXPECT_EQ(trunk.backbone().feature_dim(), features);
    // fc1 takes features ‖ 6 state values into 4096 hidden units.
    bool found = false;
    for (const auto& p : model->named_parameters()) {
      if (p.key() == "fc1.weight") {
        found = true;
        EXPECT_EQ(p.value().sizes().vec(), (std::vector<std::int64_t>{kHiddenUnits, features + kStateDim}));
      }
    }
    EXPECT_TRUE(found);
  }
}

// The state enters fc1 as it is, next to the features: no normalisation (docs/models.md
// "The agent state input"). fc1 copies state column j into hidden unit j, fc2 copies
// hidden unit k into logit k, so the logits are the raw state values.
TEST(Models, StateEntersFc1Unscaled) {
  auto model = make_model_with_set(tiny_config("covernet"), ModelTrajectorySet::fixed(parallel_lines()));
  const std::int64_t features = dynamic_cast<TrunkModelImpl&>(*model).backbone().feature_dim();
  {
    torch::NoGradGuard no_grad;
    for (auto& p : model->named_parameters()) {
      if (p.key() == "fc1.weight") {
        p.value().zero_();
        for (std::int64_t j = 0; j < kStateDim; ++j) p.value()[j][features + j] = 1.0f;
      }
      if (p.key() == "fc1.bias" || p.key() == "fc2.bias") p.value().zero_();
      if (p.key() == "fc2.weight") {
        p.value().zero_();
        for (std::int64_t k = 0; k < 5; ++k) p.value()[k][k] = 1.0f;
      }
    }
  }
  data::AgentSample s;
  s.speed_mps = 12.5, s.acceleration_mps2 = 2.25, s.heading_change_rate_radps = std::nullopt;
  const auto state = state_tensor(std::vector<data::ModelKinematics>{data::model_input_kinematics(s)});
  const auto out = model->forward(torch::rand({1, 3, 32, 32}), state);
  // speed m/s, acceleration m/s^2, yaw rate (unknown: 0), speed valid, acceleration valid.
  EXPECT_TRUE(torch::equal(out.raw[0], torch::tensor({12.5f, 2.25f, 0.0f, 1.0f, 1.0f}))) << out.raw;
}

TEST(Models, InputsAreChecked) {
  auto model = make_model_with_set(tiny_config("covernet"), ModelTrajectorySet::fixed(parallel_lines()));
  const auto images = torch::rand({2, 3, 32, 32});
  auto state = known_state(2);
  EXPECT_THROW(model->forward(torch::rand({2, 3, 64, 64}), state), InputError);  // not input_rows x input_cols
  EXPECT_THROW(model->forward(images, known_state(3)), InputError);              // rows differ
  auto nan_state = state.clone();
  nan_state[1][1] = std::nanf("");
  EXPECT_THROW(model->forward(images, nan_state), InputError);
  auto nan_images = images.clone();
  nan_images[0][1][2][3] = std::nanf("");
  EXPECT_THROW(model->forward(nan_images, state), InputError);
  const auto out = model->forward(images, state);
  auto nan_future = torch::zeros({2, kT, 2});
  nan_future[0][0][0] = std::nanf("");
  EXPECT_THROW(model->loss(out, state, nan_future), InputError);
  EXPECT_THROW(model->loss(out, state, torch::zeros({2, kT + 1, 2})), InputError);
}

// ---------------------------------------------------------------- CoverNet

TEST(CoverNet, LogitsHaveNoReLUAndLossIsCrossEntropyToTheClosestElement) {
  auto model = make_model_with_set(tiny_config("covernet"), ModelTrajectorySet::fixed(parallel_lines()));
  const auto bias = torch::tensor({-2.0f, 1.0f, 0.5f, -0.5f, 0.0f});
  set_fc2(*model, bias);
  const auto state = known_state(2);
  const auto out = model->forward(torch::rand({2, 3, 32, 32}), state);
  // Negative logits survive: no ReLU after the last layer.
  EXPECT_TRUE(torch::equal(out.raw[0], bias));
  EXPECT_TRUE(torch::allclose(out.probabilities[1], torch::softmax(bias, 0)));
  // The modes are the set itself.
  EXPECT_TRUE(torch::equal(out.modes[1], torch::from_blob(const_cast<float*>(parallel_lines().data()), {5, kT, 2})));
  // Ground truths near element 3 (x = 1) and element 0 (x = -2).
  auto future = out.modes.narrow(1, 0, 1).squeeze(1).clone();  // element 0 for both
  future[0].select(1, 0).fill_(0.9f);                           // sample 0: x = 0.9 -> element 3
  future[1].select(1, 0).fill_(-2.3f);                          // sample 1: element 0
  const auto log_p = torch::log_softmax(bias, 0);
  const double expected = -0.5 * (log_p[3].item<double>() + log_p[0].item<double>());
  EXPECT_NEAR(model->loss(out, state, future).item<double>(), expected, 1e-5);
}

TEST(CoverNet, MatchingMetricIsConfigurable) {
  // The three-way example of matching_test (T = 2) as a set: mean, max, rms pick 0, 1, 2.
  const std::vector<float> v = {1, 2, 6, 4, 3, 2, 3, 6, 2.6f, 2, 3, 6.2f};
  const auto future = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f}).reshape({1, 2, 2});
  const auto bias = torch::tensor({0.3f, -0.7f, 1.1f});
  const auto log_p = torch::log_softmax(bias, 0);
  int expected_index = 0;
  for (const char* metric : {"mean", "max", "rms"}) {
    ModelConfig c = tiny_config("covernet");
    c.horizon_points = 2;
    c.matching = *trajset::parse_metric(metric);
    auto model = make_model_with_set(c, ModelTrajectorySet::fixed(trajset::TrajectorySet(3, 2, v)));
    set_fc2(*model, bias);
    const auto out = model->forward(torch::rand({1, 3, 32, 32}), known_state(1));
    EXPECT_NEAR(model->loss(out, known_state(1), future).item<double>(), -log_p[expected_index].item<double>(), 1e-5)
        << metric;
    ++expected_index;
  }
}

// Two straight profiles (constant speed; accelerating at 1 m/s^2), T = 12.
trajset::DynamicSet straight_profiles() {
  trajset::DynamicSet set;
  set.profiles = {trajset::ControlProfile::constant(0.0, 0.0), trajset::ControlProfile::constant(0.0, 1.0)};
  return set;
}

TEST(CoverNet, DynamicSetMatchesWithinEachAgentsOwnSet) {
  ModelConfig c = tiny_config("covernet");
  c.horizon_points = 12;
  c.trajectory_set = "dyn.json";
  auto model = make_model_with_set(c, ModelTrajectorySet::dynamic(straight_profiles(), 0));
  const auto bias = torch::tensor({0.25f, -1.0f});
  set_fc2(*model, bias);
  auto state = known_state(2);
  state[0][0] = 2.0f, state[1][0] = 0.0f;
  const auto out = model->forward(torch::rand({2, 3, 32, 32}), state);
  ASSERT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{2, 2, 12, 2}));
  // Ground truth: y = 1.4 t for both. At 2 m/s the constant-speed profile (y = 2t) is
  // closer than the accelerating one; at rest the accelerating one (y = t^2/2) is.
  auto future = torch::zeros({2, 12, 2});
  for (int t = 0; t < 12; ++t) future[0][t][1] = future[1][t][1] = 1.4f * 0.5f * (t + 1);
  // Mean distances by hand: at 2 m/s |2t - 1.4t| = 0.6t (mean over t = 0.5..6: 1.95) vs
  // |2t + t^2/2 - 1.4t| (larger); at 0 m/s |1.4t| (mean 4.55) vs |t^2/2 - 1.4t| (mean 2.825).
  const auto best = closest_elements(out.modes, future, trajset::Metric::kMean);
  EXPECT_EQ(best[0].item<std::int64_t>(), 0);
  EXPECT_EQ(best[1].item<std::int64_t>(), 1);
  const auto log_p = torch::log_softmax(bias, 0);
  EXPECT_NEAR(model->loss(out, state, future).item<double>(),
              -0.5 * (log_p[0].item<double>() + log_p[1].item<double>()), 1e-5);
}

// Two speed bins: [0, 5) m/s holds lines at x = -1 and x = 1, [5, inf) lines at x = -2,
// 0 and 2 (y = t + 1 each). K = 3, so agents below 5 m/s get one padding element.
trajset::SpeedConditionedSet two_bins() {
  auto bin = [](std::initializer_list<float> xs) {
    trajset::DynamicSet set;
    set.hybrid = true;
    set.model.bicycle.horizon = kT;
    std::vector<float> v;
    for (float x : xs) {
      for (int t = 0; t < kT; ++t) v.push_back(x), v.push_back(static_cast<float>(t + 1));
    }
    set.fixed = trajset::TrajectorySet(xs.size(), kT, v);
    return set;
  };
  trajset::SpeedConditionedSet set;
  set.edges_mps = {5.0};
  set.bins = {bin({-1.0f, 1.0f}), bin({-2.0f, 0.0f, 2.0f})};
  return set;
}

TEST(CoverNet, SpeedConditionedSetGivesThePaddingNoProbabilityAndNeverAsTarget) {
  const auto dir = covernet::testing::temp_dir("model_speed_set");
  trajset::write_speed_conditioned_set(dir / "speed.json", two_bins());
  const ModelTrajectorySet set = ModelTrajectorySet::load(dir / "speed.json", kT, 0);
  ASSERT_TRUE(set.is_dynamic());
  ASSERT_EQ(set.size(), 3);
  ASSERT_TRUE(set.can_pad());
  auto state = known_state(3);
  state[0][0] = 1.0f, state[1][0] = 6.0f, state[2][0] = 4.0f;
  const auto mask = set.padding_mask(state, torch::kCPU);
  EXPECT_TRUE(torch::equal(mask, torch::tensor({false, false, true, false, false, false, false, false, true})
                                     .reshape({3, 3})));
  ModelConfig c = tiny_config("covernet");
  c.trajectory_set = dir / "speed.json";
  auto model = make_model_with_set(c, set);
  const auto bias = torch::tensor({0.5f, -0.25f, 2.0f});
  set_fc2(*model, bias);
  const auto out = model->forward(torch::rand({3, 3, 32, 32}), state);
  ASSERT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{3, 3, kT, 2}));
  // Agent 0 (bin 0): softmax over its two real elements, exactly 0 for the padding,
  // which is a copy of its element 0.
  const auto p_small = torch::softmax(bias.narrow(0, 0, 2), 0);
  EXPECT_NEAR(out.probabilities[0][0].item<float>(), p_small[0].item<float>(), 1e-6);
  EXPECT_NEAR(out.probabilities[0][1].item<float>(), p_small[1].item<float>(), 1e-6);
  EXPECT_EQ(out.probabilities[0][2].item<float>(), 0.0f);
  EXPECT_TRUE(torch::equal(out.modes[0][2], out.modes[0][0]));
  EXPECT_EQ(out.modes[0][1][0][0].item<float>(), 1.0f);
  // Agent 1 (bin 1): all three real.
  EXPECT_TRUE(torch::allclose(out.probabilities[1], torch::softmax(bias, 0)));
  EXPECT_EQ(out.modes[1][2][0][0].item<float>(), 2.0f);
  // Loss targets: agent 0's future on x = -1 is element 0 (not its copy at 2), agent 1's
  // on x = 2 element 2, agent 2's on x = 1 element 1.
  auto future = torch::zeros({3, kT, 2});
  for (int t = 0; t < kT; ++t) {
    future[0][t][0] = -1.0f, future[1][t][0] = 2.0f, future[2][t][0] = 1.0f;
    for (int b = 0; b < 3; ++b) future[b][t][1] = static_cast<float>(t + 1);
  }
  const auto best = closest_elements(out.modes, future, trajset::Metric::kMean);
  EXPECT_EQ(best[0].item<std::int64_t>(), 0);
  EXPECT_EQ(best[1].item<std::int64_t>(), 2);
  EXPECT_EQ(best[2].item<std::int64_t>(), 1);
  const auto log_small = torch::log_softmax(bias.narrow(0, 0, 2), 0), log_all = torch::log_softmax(bias, 0);
  EXPECT_NEAR(model->loss(out, state, future).item<double>(),
              -(log_small[0].item<double>() + log_all[2].item<double>() + log_small[1].item<double>()) / 3.0, 1e-5);
  // MultiPath pads its anchors the same way.
  ModelConfig mp = tiny_config("multipath");
  mp.trajectory_set = dir / "speed.json";
  mp.dynamic_anchors = true;
  auto multipath = make_model_with_set(mp, set);
  const auto mp_out = multipath->forward(torch::rand({3, 3, 32, 32}), state);
  EXPECT_EQ(mp_out.probabilities[0][2].item<float>(), 0.0f);
  EXPECT_GT(mp_out.probabilities[1][2].item<float>(), 0.0f);
  // num_modes 2: every bin has two, nothing to pad.
  EXPECT_FALSE(ModelTrajectorySet::load(dir / "speed.json", kT, 2).can_pad());
  std::filesystem::remove_all(dir);
}

// The paper's sanity check in miniature: a tiny CoverNet memorises a handful of samples.
TEST(CoverNet, TinyModelOverfitsAHandfulOfSamples) {
  torch::manual_seed(5);
  auto model = make_model_with_set(tiny_config("covernet"), ModelTrajectorySet::fixed(parallel_lines()));
  const std::int64_t n = 8;
  const auto images = torch::rand({n, 3, 32, 32});
  const auto state = known_state(n);
  // Each sample's future: a line near a chosen element (x = k - 2 + 0.2).
  const auto labels = torch::tensor({0, 3, 1, 4, 2, 0, 3, 1}, torch::kLong);
  auto future = torch::zeros({n, kT, 2});
  for (std::int64_t b = 0; b < n; ++b) {
    for (int t = 0; t < kT; ++t) {
      future[b][t][0] = static_cast<float>(labels[b].item<std::int64_t>()) - 2.0f + 0.2f;
      future[b][t][1] = static_cast<float>(t + 1);
    }
  }
  torch::optim::Adam optimizer(model->parameters(), torch::optim::AdamOptions(1e-3));
  double first = 0.0, last = 0.0;
  for (int step = 0; step < 150; ++step) {
    optimizer.zero_grad();
    const auto loss = model->loss(model->forward(images, state), state, future);
    loss.backward();
    optimizer.step();
    if (step == 0) first = loss.item<double>();
    last = loss.item<double>();
  }
  EXPECT_GT(first, 1.0);  // about ln 5 = 1.61 at the start
  EXPECT_LT(last, 0.02);
  model->eval();
  torch::NoGradGuard no_grad;
  const auto out = model->forward(images, state);
  EXPECT_TRUE(torch::equal(out.probabilities.argmax(1), labels));
}

// ---------------------------------------------------------------- MTP

TEST(Mtp, LayoutAndLossByHand) {
  ModelConfig c = tiny_config("mtp");
  c.num_modes = 2;
  c.horizon_points = 2;
  c.regression_weight = 1.0;
  auto model = make_model(c);
  // fc2 bias: mode 0 (4 coords), mode 1 (4 coords), then 2 logits (the devkit's layout).
  // Mode 0 goes straight ahead (0, 5), (0, 10); mode 1 turns right (5, 5), (10, 8).
  const auto bias = torch::tensor({0.0f, 5.0f, 0.0f, 10.0f, 5.0f, 5.0f, 10.0f, 8.0f, 0.0f, std::log(3.0f)});
  set_fc2(*model, bias);
  const auto state = known_state(1);
  const auto out = model->forward(torch::rand({1, 3, 32, 32}), state);
  EXPECT_EQ(out.modes[0][1][1][0].item<float>(), 10.0f);
  EXPECT_NEAR(out.probabilities[0][1].item<float>(), 0.75f, 1e-6);
  // Ground truth (0.5, 4), (2, 11): 10.3 degrees from mode 0's end and 41.0 from mode 1's,
  // so with 5 degrees neither matches (random pick); with 15 degrees mode 0 does.
  const auto future = torch::tensor({0.5f, 4.0f, 2.0f, 11.0f}).reshape({1, 2, 2});
  // smooth L1 of mode 0 vs gt: |d| = 0.5, 1, 2, 1 -> 0.125, 0.5, 1.5, 0.5: mean 0.65625.
  const double ce0 = std::log(4.0), ce1 = -std::log(0.75);
  // smooth L1 of mode 1: |d| = 4.5, 1, 8, 3 -> 4, 0.5, 7.5, 2.5: mean 3.625.
  c.mtp_angle_threshold_deg = 15.0;
  auto wide = make_model(c);
  set_fc2(*wide, bias);
  EXPECT_NEAR(wide->loss(wide->forward(torch::rand({1, 3, 32, 32}), state), state, future).item<double>(),
              ce0 + 0.65625, 1e-5);
  // Narrow threshold: the random pick, drawn from the default generator.
  torch::manual_seed(11);
  const std::int64_t pick = at::randint(2, {1}, c10::nullopt, at::TensorOptions().dtype(at::kLong)).item<std::int64_t>();
  torch::manual_seed(11);
  const double loss = model->loss(out, state, future).item<double>();
  EXPECT_NEAR(loss, pick == 0 ? ce0 + 0.65625 : ce1 + 3.625, 1e-5);
  // alpha scales the regression term.
  c.mtp_angle_threshold_deg = 15.0;
  c.regression_weight = 3.0;
  auto heavy = make_model(c);
  set_fc2(*heavy, bias);
  EXPECT_NEAR(heavy->loss(heavy->forward(torch::rand({1, 3, 32, 32}), state), state, future).item<double>(),
              ce0 + 3.0 * 0.65625, 1e-5);
}

// ---------------------------------------------------------------- MultiPath

TEST(MultiPath, ModesAreAnchorsPlusResidualsAndTheBestAnchorIsByAnchorDistance) {
  ModelConfig c = tiny_config("multipath");
  c.num_modes = 2;  // the first 2 of the 5 lines: x = -2 and x = -1
  auto model = make_model_with_set(c, ModelTrajectorySet::fixed(parallel_lines()));
  // Residuals: anchor 0 shifted by +3 in x (onto x = 1), anchor 1 by +0.5 (x = -0.5).
  std::vector<float> b;
  for (int t = 0; t < kT; ++t) b.push_back(3.0f), b.push_back(0.0f);
  for (int t = 0; t < kT; ++t) b.push_back(0.5f), b.push_back(0.0f);
  b.push_back(1.0f), b.push_back(-1.0f);  // logits
  set_fc2(*model, torch::tensor(b));
  const auto state = known_state(1);
  const auto out = model->forward(torch::rand({1, 3, 32, 32}), state);
  EXPECT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{1, 2, kT, 2}));
  EXPECT_NEAR(out.modes[0][0][2][0].item<float>(), 1.0f, 1e-6);
  EXPECT_NEAR(out.modes[0][1][2][0].item<float>(), -0.5f, 1e-6);
  EXPECT_NEAR(out.modes[0][1][2][1].item<float>(), 3.0f, 1e-6);
  // Ground truth x = 1: the regressed mode 0 sits on it, but anchor 1 (x = -1, 2 m away)
  // is nearer than anchor 0 (x = -2, 3 m): anchor 1 is the target, its mode regressed.
  auto future = torch::zeros({1, kT, 2});
  for (int t = 0; t < kT; ++t) future[0][t][0] = 1.0f, future[0][t][1] = static_cast<float>(t + 1);
  const double ce1 = -torch::log_softmax(torch::tensor({1.0f, -1.0f}), 0)[1].item<double>();
  // mode 1 - gt: x differs by 1.5 at every point: smooth L1 1.0, y 0: mean over 6 = 0.5.
  EXPECT_NEAR(model->loss(out, state, future).item<double>(), ce1 + 1.0 * 0.5, 1e-5);
  // Gradient only through the best anchor's residual: anchor 0's bias gets none.
  model->zero_grad();
  model->loss(out, state, future).backward();
  auto& trunk = dynamic_cast<TrunkModelImpl&>(*model);
  const auto g = trunk.fc2()->bias.grad();
  EXPECT_EQ(g.narrow(0, 0, 2 * kT).abs().sum().item<float>(), 0.0f);
  EXPECT_GT(g.narrow(0, 2 * kT, 2 * kT).abs().sum().item<float>(), 0.0f);
}

TEST(MultiPath, DynamicAnchorsFollowTheAgentsSpeed) {
  ModelConfig c = tiny_config("multipath");
  c.horizon_points = 12;
  c.trajectory_set = "dyn.json";
  c.dynamic_anchors = true;
  auto model = make_model_with_set(c, ModelTrajectorySet::dynamic(straight_profiles(), 0));
  set_fc2(*model, torch::zeros({2 * (2 * 12 + 1)}));  // zero residuals: modes = anchors
  auto state = known_state(2);
  state[0][0] = 2.0f, state[1][0] = 4.0f;
  const auto out = model->forward(torch::rand({2, 3, 32, 32}), state);
  // Constant-speed anchor at the last point (6 s): y = 6 v.
  EXPECT_NEAR(out.modes[0][0][11][1].item<float>(), 12.0f, 1e-3);
  EXPECT_NEAR(out.modes[1][0][11][1].item<float>(), 24.0f, 1e-3);
  EXPECT_NEAR(out.modes[1][1][11][1].item<float>(), 24.0f + 18.0f, 1e-3);  // + t^2 / 2
}

// ---------------------------------------------------------------- factory and weights

TEST(MakeModel, ReadsTheSetFileAndTheBackboneWeights) {
  const auto dir = covernet::testing::temp_dir("make_model");
  const trajset::TrajectorySet lines = parallel_lines();
  io::write_npy(dir / "set.npy", {5, kT, 2}, lines.values());
  ModelConfig c = tiny_config("covernet");
  c.trajectory_set = dir / "set.npy";
  c.num_modes = 4;
  torch::manual_seed(8);
  auto donor = make_backbone("tiny");
  save_state_dict(*donor, dir / "tiny.pt");
  c.backbone_weights = dir / "tiny.pt";
  auto model = make_model(c);
  auto& trunk = dynamic_cast<SetModelImpl&>(*model);
  EXPECT_EQ(trunk.trajectory_set().size(), 4);
  for (const auto& p : donor->named_parameters()) {
    bool same = false;
    for (const auto& q : model->named_parameters()) {
      if (q.key() == "backbone." + p.key()) same = torch::equal(q.value(), p.value());
    }
    EXPECT_TRUE(same) << p.key();
  }
  // The set is a buffer, so checkpoints hold it.
  bool has_set = false;
  for (const auto& b : model->named_buffers()) has_set = has_set || b.key() == "trajectory_set";
  EXPECT_TRUE(has_set);
  // Mismatched weights: an InputError naming the file.
  save_state_dict(*make_backbone("resnet18"), dir / "r18.pt");
  c.backbone_weights = dir / "r18.pt";
  try {
    make_model(c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r18.pt"), std::string::npos) << e.what();
  }
  c.backbone_weights.clear();
  c.num_modes = 6;
  EXPECT_THROW(make_model(c), InputError);  // 6 of 5
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::model
