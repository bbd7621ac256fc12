#include "covernet/model/model_inputs.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/set_file.hpp"

namespace covernet::model {
namespace {

TEST(StateTensor, LayoutAndFlags) {
  data::AgentSample known, first_frame;
  known.speed_mps = 4.5, known.acceleration_mps2 = -1.25, known.heading_change_rate_radps = 0.125;
  // The devkit's NaN on an agent's first annotation: no value at all.
  first_frame.speed_mps = 3.0;
  first_frame.acceleration_mps2 = std::nullopt;
  first_frame.heading_change_rate_radps = std::nan("");
  const std::vector<data::ModelKinematics> k = {data::model_input_kinematics(known),
                                                data::model_input_kinematics(first_frame)};
  const auto s = state_tensor(k);
  ASSERT_EQ(s.sizes().vec(), (std::vector<std::int64_t>{2, kStateDim}));
  EXPECT_EQ(s.scalar_type(), torch::kFloat32);
  const auto expected = torch::tensor({4.5f, -1.25f, 0.125f, 1.0f, 1.0f, 1.0f,  //
                                       3.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f})
                            .reshape({2, 6});
  EXPECT_TRUE(torch::equal(s, expected)) << s;
  EXPECT_FALSE(torch::isnan(s).any().item<bool>());
  EXPECT_NO_THROW(check_state(s, "batch"));
  EXPECT_EQ(state_tensor({}).size(0), 0);
}

std::string state_error(data::ModelKinematics k) {
  try {
    state_tensor(std::vector<data::ModelKinematics>{data::ModelKinematics{}, k});
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// NaN can only come in through a hand-made ModelKinematics: refused, naming the row.
TEST(StateTensor, NaNPolicyIsEnforced) {
  data::ModelKinematics k;
  k.speed_mps = std::nanf(""), k.speed_valid = 1;
  EXPECT_EQ(state_error(k), "state row 1: speed is NaN");
  k = {}, k.acceleration_mps2 = INFINITY, k.acceleration_valid = 1;
  EXPECT_EQ(state_error(k), "state row 1: acceleration is infinite");
  k = {}, k.heading_change_rate_radps = 0.5f;  // a value marked unknown
  EXPECT_NE(state_error(k).find("yaw rate is 0.5"), std::string::npos);
  k = {}, k.speed_valid = 0.5f;
  EXPECT_NE(state_error(k).find("speed valid flag is 0.5"), std::string::npos);
  k = {}, k.speed_mps = -1.0f, k.speed_valid = 1;
  EXPECT_NE(state_error(k).find("speed is negative"), std::string::npos);

  auto t = torch::zeros({3, kStateDim});
  EXPECT_NO_THROW(check_state(t, "b"));
  t[2][2] = std::nanf("");
  t[2][5] = 1;
  try {
    check_state(t, "b");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "b: state row 2: yaw rate is NaN");
  }
  EXPECT_THROW(check_state(torch::zeros({3, 3}), "b"), InputError);                     // the devkit's 3 values
  EXPECT_THROW(check_state(torch::zeros({3, kStateDim}, torch::kFloat64), "b"), InputError);
}

// A tiny fixed set: element k is the straight line x = k, y = 1, 2, ..., T.
std::filesystem::path write_fixed(const std::filesystem::path& dir, std::size_t k_count, std::size_t horizon) {
  std::vector<float> v;
  for (std::size_t k = 0; k < k_count; ++k) {
    for (std::size_t t = 0; t < horizon; ++t) v.push_back(static_cast<float>(k)), v.push_back(static_cast<float>(t + 1));
  }
  const auto path = dir / "set.npy";
  io::write_npy(path, {k_count, horizon, 2}, v);
  return path;
}

TEST(ModelTrajectorySet, FixedSetFromNpyWithPrefix) {
  const auto dir = covernet::testing::temp_dir("model_set_fixed");
  const auto path = write_fixed(dir, 5, 3);
  const auto all = ModelTrajectorySet::load(path, 3, 0);
  EXPECT_FALSE(all.is_dynamic());
  EXPECT_EQ(all.size(), 5);
  EXPECT_EQ(all.fixed_tensor()[4][2][0].item<float>(), 4.0f);
  EXPECT_EQ(all.fixed_tensor()[4][2][1].item<float>(), 3.0f);
  const auto first3 = ModelTrajectorySet::load(path, 3, 3);
  EXPECT_EQ(first3.size(), 3);
  EXPECT_TRUE(torch::equal(first3.fixed_tensor(), all.fixed_tensor().narrow(0, 0, 3)));
  EXPECT_TRUE(torch::equal(all.prefix(2).fixed_tensor(), all.fixed_tensor().narrow(0, 0, 2)));
  // The batch view is the set for every row.
  const auto batch = all.for_batch(torch::zeros({2, kStateDim}), torch::kCPU);
  EXPECT_EQ(batch.sizes().vec(), (std::vector<std::int64_t>{2, 5, 3, 2}));
  EXPECT_TRUE(torch::equal(batch[1], all.fixed_tensor()));

  auto message = [&](std::size_t horizon, std::size_t max_size) -> std::string {
    try {
      ModelTrajectorySet::load(path, horizon, max_size);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(12, 0).find("trajectories have 3 points, the model predicts 12"), std::string::npos);
  EXPECT_NE(message(3, 6).find("holds 5 trajectories, 6 asked for"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(ModelTrajectorySet, PublishedPickle) {
  COVERNET_REQUIRE_SHARED("trajsets/epsilon_8.pkl");
  const auto set = ModelTrajectorySet::load(covernet::testing::shared_data() / "trajsets/epsilon_8.pkl", 12, 0);
  EXPECT_EQ(set.size(), 64);  // the published epsilon = 8 set
  EXPECT_EQ(set.horizon(), 12);
}

// Profiles: straight at constant speed, straight accelerating at 1 m/s^2, turning left.
trajset::DynamicSet three_profile_set() {
  trajset::DynamicSet set;
  set.profiles = {trajset::ControlProfile::constant(0.0, 0.0), trajset::ControlProfile::constant(0.0, 1.0),
                  trajset::ControlProfile::constant(1.0, 0.0)};
  set.epsilon_m = 2.0;
  return set;
}

TEST(ModelTrajectorySet, DynamicSetMaterialisedPerAgentSpeed) {
  const auto dir = covernet::testing::temp_dir("model_set_dynamic");
  trajset::write_dynamic_set(dir / "dyn.json", three_profile_set());
  const auto set = ModelTrajectorySet::load(dir / "dyn.json", 12, 0);
  ASSERT_TRUE(set.is_dynamic());
  EXPECT_EQ(set.size(), 3);
  // Speeds 2 and 0.5 m/s (knot speeds: no interpolation) and unknown (0 by the policy).
  auto state = torch::zeros({3, kStateDim});
  state[0][0] = 2.0f, state[0][3] = 1.0f;
  state[1][0] = 0.5f, state[1][3] = 1.0f;
  const auto batch = set.for_batch(state, torch::kCPU);
  ASSERT_EQ(batch.sizes().vec(), (std::vector<std::int64_t>{3, 3, 12, 2}));
  for (int b = 0; b < 3; ++b) {
    const double v = b == 0 ? 2.0 : b == 1 ? 0.5 : 0.0;
    for (int t = 0; t < 12; ++t) {
      const double time_s = 0.5 * (t + 1);
      // Straight ahead: (0, v t); accelerating: (0, v t + t^2 / 2).
      EXPECT_NEAR(batch[b][0][t][0].item<float>(), 0.0, 1e-4);
      EXPECT_NEAR(batch[b][0][t][1].item<float>(), v * time_s, 1e-3) << b << " " << t;
      EXPECT_NEAR(batch[b][1][t][1].item<float>(), v * time_s + 0.5 * time_s * time_s, 1e-3) << b << " " << t;
    }
    // Left turn: ends left (x < 0) of the straight line when moving.
    if (v > 0) {
      EXPECT_LT(batch[b][2][11][0].item<float>(), -0.1f);
    }
  }
  // Exactly what trajset materialises, element by element.
  const auto direct = trajset::read_dynamic_set(dir / "dyn.json").materialise(2.0);
  for (std::size_t k = 0; k < 3; ++k) {
    for (std::size_t i = 0; i < 24; ++i) {
      EXPECT_EQ(batch[0].reshape({3, 24})[static_cast<std::int64_t>(k)][static_cast<std::int64_t>(i)].item<float>(),
                direct.trajectory(k)[i]);
    }
  }
  // Between knots, repeated speeds in a batch, a fresh set (no cache): still exactly
  // DynamicSet::materialise.
  const auto fresh = ModelTrajectorySet::load(dir / "dyn.json", 12, 0);
  auto between = torch::zeros({3, kStateDim});
  const float speeds[3] = {1.37f, 7.3f, 1.37f};
  for (int b = 0; b < 3; ++b) between[b][0] = speeds[b], between[b][3] = 1.0f;
  const auto rows = fresh.for_batch(between, torch::kCPU);
  const auto dyn = trajset::read_dynamic_set(dir / "dyn.json");
  for (int b = 0; b < 3; ++b) {
    const auto m = dyn.materialise(speeds[b]);
    const auto expected = torch::from_blob(const_cast<float*>(m.data()), {3, 12, 2}, torch::kFloat32);
    EXPECT_TRUE(torch::equal(rows[b], expected)) << "speed " << speeds[b];
    EXPECT_TRUE(torch::equal(fresh.materialise(speeds[b]), expected));
  }
  // num_modes 2: the first two profiles.
  const auto two = ModelTrajectorySet::load(dir / "dyn.json", 12, 2);
  EXPECT_EQ(two.size(), 2);
  EXPECT_TRUE(torch::equal(two.for_batch(state, torch::kCPU), batch.narrow(1, 0, 2)));
  EXPECT_THROW(set.materialise(-1.0f), InputError);
  // -0.0 is the speed 0 (it passes the >= 0 check): one row for both, in any order, on a
  // fresh set (the rows are cached by bit pattern).
  const auto zeros = ModelTrajectorySet::load(dir / "dyn.json", 12, 0);
  auto signed_zero = torch::zeros({2, kStateDim});
  signed_zero[0][0] = -0.0f, signed_zero[0][3] = 1.0f;
  signed_zero[1][0] = 0.0f, signed_zero[1][3] = 1.0f;
  const auto zero_rows = zeros.for_batch(signed_zero, torch::kCPU);
  ASSERT_EQ(zero_rows.sizes().vec(), (std::vector<std::int64_t>{2, 3, 12, 2}));
  EXPECT_TRUE(torch::equal(zero_rows[0], zero_rows[1]));
  EXPECT_TRUE(torch::equal(zero_rows[1], batch[2]));  // the unknown speed: 0 by the policy
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::model
