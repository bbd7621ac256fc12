#include "covernet/model/physics_element.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/geometry/frames.hpp"
#include "covernet/model/matching.hpp"
#include "covernet/model/model_inputs.hpp"
#include "covernet/model/models.hpp"
#include "covernet/predict/physics.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"

namespace covernet::model {
namespace {

torch::Tensor state_of(const data::AgentSample& s) {
  return state_tensor(std::vector<data::ModelKinematics>{data::model_input_kinematics(s)});
}

TEST(PhysicsElement, TimesAreTheBaselinesHalfSecondSteps) {
  const auto t = constant_velocity_times(12);
  ASSERT_EQ(t.sizes().vec(), (std::vector<std::int64_t>{12}));
  for (int i = 0; i < 12; ++i) EXPECT_EQ(t[i].item<float>(), 0.5f * static_cast<float>(i + 1)) << i;
  EXPECT_EQ(constant_velocity_times(1).size(0), 1);
  EXPECT_EQ(constant_velocity_times(3)[2].item<float>(), 1.5f);
}

TEST(PhysicsElement, ByHandStraightAheadAtTheAgentsSpeed) {
  auto state = torch::zeros({2, kStateDim});
  state[0][0] = 2.0f, state[0][3] = 1.0f;  // 2 m/s: 1 m per half second
  const auto e = constant_velocity_element(state, constant_velocity_times(12), torch::kCPU);
  ASSERT_EQ(e.sizes().vec(), (std::vector<std::int64_t>{2, 12, 2}));
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(e[0][i][0].item<float>(), 0.0f);
    EXPECT_EQ(e[0][i][1].item<float>(), static_cast<float>(i + 1));
  }
  // Row 1: speed unknown (0 with flag 0 by the NaN policy): the element stays at the origin.
  EXPECT_EQ(e[1].abs().max().item<float>(), 0.0f);
}

// The element equals the constant_velocity_heading baseline's prediction, moved into the
// agent frame, to float32 rounding: for a known speed at an arbitrary pose, and for an
// unknown one (the baseline's NaN -> 0 rule: it stands still).
TEST(PhysicsElement, AgreesWithTheConstantVelocityHeadingBaseline) {
  data::AgentSample s;
  s.instance_token = "i", s.sample_token = "s";
  s.translation = {612.25, -1048.5, 1.0};
  s.yaw_rad = 2.3;
  s.speed_mps = 7.3;
  s.acceleration_mps2 = 1.5;  // ignored by this baseline
  s.heading_change_rate_radps = 0.2;
  const predict::ConstantVelocityHeading baseline;
  const geometry::AgentFrame frame({s.translation[0], s.translation[1]}, s.yaw_rad);
  for (const bool known : {true, false}) {
    if (!known) s.speed_mps = std::nullopt;
    const predict::Prediction p = baseline.predict(s);
    const std::vector<geometry::Vec2> local = frame.to_local(p.modes.at(0));
    ASSERT_EQ(local.size(), 12u);
    const auto e = constant_velocity_element(state_of(s), constant_velocity_times(12), torch::kCPU);
    for (std::size_t i = 0; i < local.size(); ++i) {
      const auto t = static_cast<std::int64_t>(i);
      EXPECT_NEAR(e[0][t][0].item<float>(), local[i].x, 1e-5) << i << " known " << known;
      EXPECT_NEAR(e[0][t][1].item<float>(), local[i].y, 1e-5 * (1.0 + std::abs(local[i].y))) << i;
    }
    if (known) {
      EXPECT_NEAR(local.back().y, 7.3 * 6.0, 1e-9);  // the baseline itself, 6 s ahead
    }
  }
}

ModelConfig covernet_with_element(int horizon) {
  ModelConfig c;
  c.kind = config::ModelKind::kCoverNet;
  c.backbone = config::Backbone::kTiny;
  c.input_rows = c.input_cols = 32;
  c.horizon_points = horizon;
  c.trajectory_set = "in-memory.npy";
  c.physics_element = config::PhysicsElement::kConstantVelocityHeading;
  return c;
}

// Two lines at x = -1 and x = 1 (y = t + 1), T = 3.
trajset::TrajectorySet two_lines() {
  return trajset::TrajectorySet(2, 3, {-1, 1, -1, 2, -1, 3, 1, 1, 1, 2, 1, 3});
}

TEST(PhysicsElement, CoverNetRanksItAsElementKAndLearnsItAsTheTarget) {
  auto model = make_model_with_set(covernet_with_element(3), ModelTrajectorySet::fixed(two_lines()));
  auto& covernet = dynamic_cast<CoverNetImpl&>(*model);
  EXPECT_EQ(covernet.num_modes(), 3);
  ASSERT_EQ(covernet.fc2()->bias.size(0), 3);  // K + 1 logits
  {
    torch::NoGradGuard no_grad;
    covernet.fc2()->weight.zero_();
    covernet.fc2()->bias.copy_(torch::tensor({0.5f, -0.5f, 1.0f}));
  }
  auto state = torch::zeros({2, kStateDim});
  state[0][0] = 4.0f, state[0][3] = 1.0f;  // 4 m/s; agent 1's speed unknown
  const auto out = model->forward(torch::rand({2, 3, 32, 32}), state);
  ASSERT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{2, 3, 3, 2}));
  ASSERT_EQ(out.probabilities.sizes().vec(), (std::vector<std::int64_t>{2, 3}));
  EXPECT_TRUE(torch::allclose(out.probabilities[0], torch::softmax(torch::tensor({0.5f, -0.5f, 1.0f}), 0)));
  // The set first, unchanged; the element last: (0, 2), (0, 4), (0, 6) at 4 m/s.
  EXPECT_TRUE(torch::equal(out.modes[0][1], torch::tensor({1.0f, 1.0f, 1.0f, 2.0f, 1.0f, 3.0f}).reshape({3, 2})));
  EXPECT_TRUE(torch::equal(out.modes[0][2], torch::tensor({0.0f, 2.0f, 0.0f, 4.0f, 0.0f, 6.0f}).reshape({3, 2})));
  EXPECT_EQ(out.modes[1][2].abs().max().item<float>(), 0.0f);
  // Futures: agent 0 drives straight on at 4 m/s, (0.1, 2t): the element is closest (mean
  // distance 0.1, against 1.1 for x = 1). Agent 1 on x = -1: element 0.
  auto future = torch::zeros({2, 3, 2});
  for (int t = 0; t < 3; ++t) {
    future[0][t][0] = 0.1f, future[0][t][1] = 2.0f * static_cast<float>(t + 1);
    future[1][t][0] = -1.0f, future[1][t][1] = static_cast<float>(t + 1);
  }
  const auto best = closest_elements(out.modes, future, trajset::Metric::kMean);
  EXPECT_EQ(best[0].item<std::int64_t>(), 2);
  EXPECT_EQ(best[1].item<std::int64_t>(), 0);
  const auto log_p = torch::log_softmax(torch::tensor({0.5f, -0.5f, 1.0f}), 0);
  EXPECT_NEAR(model->loss(out, state, future).item<double>(), -0.5 * (log_p[2].item<double>() + log_p[0].item<double>()),
              1e-5);
  // No buffer for the element: the state dict is that of a model without it, but fc2.
  for (const auto& b : model->named_buffers()) {
    if (b.key() == "trajectory_set") {
      EXPECT_EQ(b.value().size(0), 2);
    }
  }
}

// A dynamic set and padding: the element is never padding, whatever the agent's bin.
TEST(PhysicsElement, WithADynamicSetTheElementFollowsTheSpeedToo) {
  trajset::DynamicSet set;
  set.profiles = {trajset::ControlProfile::constant(0.0, 1.0)};  // accelerating at 1 m/s^2
  ModelConfig c = covernet_with_element(12);
  c.trajectory_set = "dyn.json";
  auto model = make_model_with_set(c, ModelTrajectorySet::dynamic(set, 0));
  auto state = torch::zeros({1, kStateDim});
  state[0][0] = 3.0f, state[0][3] = 1.0f;
  const auto out = model->forward(torch::rand({1, 3, 32, 32}), state);
  ASSERT_EQ(out.modes.sizes().vec(), (std::vector<std::int64_t>{1, 2, 12, 2}));
  EXPECT_NEAR(out.modes[0][1][11][1].item<float>(), 18.0f, 1e-6);           // 3 m/s * 6 s
  EXPECT_NEAR(out.modes[0][0][11][1].item<float>(), 18.0f + 18.0f, 1e-2);  // + t^2 / 2
  EXPECT_GT(out.probabilities[0][1].item<float>(), 0.0f);
}

// A speed-conditioned set: bin [0, 5) m/s holds one line (x = -1), bin [5, inf) two
// (x = -1, 1), so K = 2 and a slow agent gets one padding element. The physics element
// after it is never padding.
TEST(PhysicsElement, IsNeverPadding) {
  auto bin = [](std::initializer_list<float> xs) {
    trajset::DynamicSet set;
    set.hybrid = true;
    set.model.bicycle.horizon = 3;
    std::vector<float> v;
    for (float x : xs) {
      for (int t = 0; t < 3; ++t) v.push_back(x), v.push_back(static_cast<float>(t + 1));
    }
    set.fixed = trajset::TrajectorySet(xs.size(), 3, v);
    return set;
  };
  trajset::SpeedConditionedSet set;
  set.edges_mps = {5.0};
  set.bins = {bin({-1.0f}), bin({-1.0f, 1.0f})};
  ModelConfig c = covernet_with_element(3);
  c.trajectory_set = "speed.json";
  auto model = make_model_with_set(c, ModelTrajectorySet::speed_conditioned(set, 0));
  auto state = torch::zeros({2, kStateDim});
  state[0][0] = 1.0f, state[0][3] = 1.0f;
  state[1][0] = 6.0f, state[1][3] = 1.0f;
  const auto out = model->forward(torch::rand({2, 3, 32, 32}), state);
  ASSERT_EQ(out.probabilities.sizes().vec(), (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(out.probabilities[0][1].item<float>(), 0.0f);  // the slow agent's padding
  EXPECT_GT(out.probabilities[0][2].item<float>(), 0.0f);  // its physics element
  EXPECT_GT(out.probabilities[1][1].item<float>(), 0.0f);
  EXPECT_NEAR(out.modes[0][2][2][1].item<float>(), 1.5f, 1e-6);  // 1 m/s * 1.5 s
  EXPECT_NEAR(out.modes[1][2][2][1].item<float>(), 9.0f, 1e-6);
}

TEST(PhysicsElement, OtherKindsRefuseIt) {
  ModelConfig c = covernet_with_element(3);
  c.kind = config::ModelKind::kMultiPath;
  EXPECT_THROW(make_model_with_set(c, ModelTrajectorySet::fixed(two_lines())), InputError);
}

}  // namespace
}  // namespace covernet::model
