#include "covernet/predict/physics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/predict/submission.hpp"
#include "helper_reference.hpp"

namespace covernet::predict {
namespace {

data::AgentSample sample_at(double x, double y, double yaw, std::optional<double> speed,
                            std::optional<double> accel, std::optional<double> yaw_rate) {
  data::AgentSample s;
  // Constructed, not assigned from literals: GCC 12 warns falsely (-Wrestrict) on the latter.
  s.instance_token = std::string(1, 'i');
  s.sample_token = std::string(1, 's');
  s.translation = {x, y, 0.5};
  s.rotation = geometry::Quaternion::from_yaw(yaw);
  s.yaw_rad = yaw;
  s.speed_mps = speed;
  s.acceleration_mps2 = accel;
  s.heading_change_rate_radps = yaw_rate;
  return s;
}

TEST(PhysicsOptions, DevkitHorizonRules) {
  EXPECT_EQ(PhysicsOptions{}.timesteps(), 12u);
  EXPECT_EQ((PhysicsOptions{3.0, 2}).timesteps(), 6u);
  EXPECT_EQ((PhysicsOptions{0.5, 2}).timesteps(), 1u);
  EXPECT_NE((PhysicsOptions{6.25, 2}).validate().find("seconds_ahead = 6.25: must be a positive multiple of 0.5 s"),
            std::string::npos);
  EXPECT_NE((PhysicsOptions{0.0, 2}).validate().find("seconds_ahead = 0"), std::string::npos);
  EXPECT_EQ((PhysicsOptions{6.0, 0}).validate(), "frequency_hz = 0: must be positive");
  EXPECT_EQ((PhysicsOptions{6.0, 2}).validate(), "");
  EXPECT_THROW(ConstantVelocityHeading(PhysicsOptions{6.0, 0}), InputError);
  EXPECT_THROW(ConstantVelocityHeading(PhysicsOptions{5.3, 2}), InputError);
}

TEST(Kinematics, UnknownQuantitiesBecomeZero) {
  const auto k = kinematics_from_sample(sample_at(1, 2, 0.3, std::nullopt, NAN, std::nullopt));
  EXPECT_EQ(k.speed_mps, 0.0);
  EXPECT_EQ(k.acceleration_mps2, 0.0);
  EXPECT_EQ(k.yaw_rate_radps, 0.0);
  EXPECT_EQ(k.vx_mps, 0.0);
  EXPECT_EQ(k.x_m, 1.0);
  EXPECT_EQ(k.y_m, 2.0);
  const auto k2 = kinematics_from_sample(sample_at(0, 0, std::numbers::pi / 2, 2.0, -1.0, 0.1));
  EXPECT_NEAR(k2.vx_mps, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(k2.vy_mps, 2.0);
  EXPECT_DOUBLE_EQ(k2.ay_mps2, -1.0);
}

TEST(Baselines, HandComputedStraightLine) {
  // East at 2 m/s, accelerating at 1 m/s^2, not turning.
  const auto k = kinematics_from_sample(sample_at(10, 20, 0.0, 2.0, 1.0, 0.0));
  const auto cv = constant_velocity_heading(k);
  const auto ca = constant_acceleration_heading(k);
  const auto cs = constant_speed_yaw_rate(k);
  const auto cm = constant_magnitude_acceleration_yaw_rate(k);
  ASSERT_EQ(cv.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    const double t = 0.5 * (i + 1);
    EXPECT_DOUBLE_EQ(cv[i].x, 10 + 2 * t);
    EXPECT_DOUBLE_EQ(cv[i].y, 20);
    EXPECT_DOUBLE_EQ(ca[i].x, 10 + 2 * t + 0.5 * t * t);
    EXPECT_DOUBLE_EQ(cs[i].x, 10 + 2 * t);
    // Speed grows by 0.5 m/s per step after each step: x_n = 10 + n + n (n - 1) / 8.
    const int n = i + 1;
    EXPECT_DOUBLE_EQ(cm[i].x, 10 + n + n * (n - 1) / 8.0);
  }
  EXPECT_DOUBLE_EQ(cm.back().x, 38.5);
}

TEST(Baselines, HandComputedTurn) {
  // North at 1 m/s turning left at pi/2 rad/s: first step straight north, then heading
  // 3 pi / 4 for the second.
  const double pi = std::numbers::pi;
  const auto k = kinematics_from_sample(sample_at(0, 0, pi / 2, 1.0, std::nullopt, pi / 2));
  const auto cs = constant_speed_yaw_rate(k);
  EXPECT_NEAR(cs[0].x, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(cs[0].y, 0.5);
  EXPECT_NEAR(cs[1].x, -0.5 * std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(cs[1].y, 0.5 + 0.5 * std::sqrt(0.5), 1e-15);
  // Unknown acceleration: the magnitude model equals the constant-speed one.
  EXPECT_EQ(constant_magnitude_acceleration_yaw_rate(k), cs);
  // Constant velocity ignores the yaw rate.
  EXPECT_NEAR(constant_velocity_heading(k).back().x, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(constant_velocity_heading(k).back().y, 6.0);
}

TEST(ConstantVelocityHeading, UnknownSpeedStandsStill) {
  const auto p = ConstantVelocityHeading().predict(sample_at(5, 6, 1.0, std::nullopt, std::nullopt, std::nullopt));
  EXPECT_EQ(p.token(), "i_s");
  ASSERT_EQ(p.num_modes(), 1u);
  EXPECT_EQ(p.probabilities, std::vector<double>{1.0});
  for (const auto& v : p.modes[0]) EXPECT_EQ(v, (geometry::Vec2{5, 6}));
  EXPECT_NO_THROW(validate(p));
}

TEST(PhysicsOracle, PicksTheModelClosestToTheFuture) {
  auto s = sample_at(0, 0, 0.2, 3.0, 0.8, 0.3);
  const auto k = kinematics_from_sample(s);
  for (const auto& truth : {constant_acceleration_heading(k), constant_speed_yaw_rate(k),
                            constant_magnitude_acceleration_yaw_rate(k), constant_velocity_heading(k)}) {
    s.future_global = truth;
    // A small disturbance keeps the choice.
    for (auto& v : s.future_global) v.x += 0.01;
    EXPECT_EQ(PhysicsOracle().predict(s).modes[0], truth);
  }
}

TEST(PhysicsOracle, NeedsTheFullFuture) {
  auto s = sample_at(0, 0, 0.0, 1.0, 0.0, 0.0);
  s.future_global.assign(11, {0, 0});
  try {
    PhysicsOracle().predict(s);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("i_s has 11 future points, the oracle needs 12"), std::string::npos)
        << e.what();
  }
  s.future_global.assign(14, {0, 0});  // longer is fine: the first 12 are the 6 s truth
  EXPECT_NO_THROW(PhysicsOracle().predict(s));
}

TEST(MakePhysicsPredictor, KnowsTheCliNames) {
  EXPECT_EQ(make_physics_predictor("constant_velocity_heading")->name(), "constant_velocity_heading");
  EXPECT_EQ(make_physics_predictor("physics_oracle")->name(), "physics_oracle");
  try {
    make_physics_predictor("kalman");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("kalman"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("physics_oracle"), std::string::npos);
  }
}

// Our baselines on the devkit helper's inputs equal the devkit's own predictions.
void expect_matches_devkit(const std::string& model) {
  const auto samples = testing::read_helper_reference(testing::helper_reference_path());
  ASSERT_EQ(samples.size(), 43u);
  const auto reference = read_submission(testing::shared_data() / "reference" /
                                         ("predictions_" + model + "_scene-0103.json"));
  ASSERT_EQ(reference.size(), 43u);
  std::map<std::string, const Prediction*> by_token;
  for (const auto& p : reference) by_token[p.token()] = &p;
  const auto predictor = make_physics_predictor(model);
  const auto ours = predictor->predict_batch(samples);
  double worst = 0.0;
  for (const auto& p : ours) {
    ASSERT_TRUE(by_token.count(p.token())) << p.token();
    const Prediction& ref = *by_token[p.token()];
    ASSERT_EQ(p.num_modes(), 1u);
    ASSERT_EQ(ref.num_modes(), 1u);
    ASSERT_EQ(p.modes[0].size(), ref.modes[0].size()) << p.token();
    EXPECT_EQ(p.probabilities, ref.probabilities);
    for (std::size_t t = 0; t < p.modes[0].size(); ++t) {
      const double d = (p.modes[0][t] - ref.modes[0][t]).norm();
      worst = std::max(worst, d);
      EXPECT_LE(d, 1e-6) << model << " " << p.token() << " point " << t;
    }
  }
  ::testing::Test::RecordProperty("max_deviation_m", std::to_string(worst));
  std::cout << model << ": max deviation from the devkit " << worst << " m\n";
}

TEST(DevkitReference, ConstantVelocityHeadingScene0103) {
  COVERNET_REQUIRE_SHARED("reference/helper_scene-0103.json");
  expect_matches_devkit("constant_velocity_heading");
}

TEST(DevkitReference, PhysicsOracleScene0103) {
  COVERNET_REQUIRE_SHARED("reference/helper_scene-0103.json");
  expect_matches_devkit("physics_oracle");
}

}  // namespace
}  // namespace covernet::predict
