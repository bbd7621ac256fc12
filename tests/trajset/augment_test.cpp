#include "covernet/trajset/augment.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

// One future of two points: (1, 2), (3, 4); state (5 m/s, 0.5 m/s^2, 0.1 rad/s).
const TrajectorySet kOne(1, 2, {1, 2, 3, 4});
const std::vector<float> kState{5.0f, 0.5f, 0.1f};

TEST(Augment, NoOptionsGiveTheFuturesBack) {
  const AugmentedFutures a = augment_futures(kOne, kState, {});
  EXPECT_EQ(a.futures.values(), kOne.values());
  EXPECT_EQ(a.states, kState);
}

TEST(Augment, HandComputedVariantsInTheirOrder) {
  AugmentOptions o;
  o.mirror = true;
  o.scales = {2.0};
  o.rotations_deg = {90.0 / 2.0};  // 45 degrees
  ASSERT_EQ(o.variants(), 8u);
  const AugmentedFutures a = augment_futures(kOne, kState, o);
  ASSERT_EQ(a.futures.size(), 8u);
  const double h = std::sqrt(0.5);
  auto expect_point = [&](std::size_t v, std::size_t t, double x, double y) {
    EXPECT_FLOAT_EQ(a.futures.trajectory(v)[2 * t], static_cast<float>(x)) << "variant " << v << " t " << t;
    EXPECT_FLOAT_EQ(a.futures.trajectory(v)[2 * t + 1], static_cast<float>(y)) << "variant " << v << " t " << t;
  };
  expect_point(0, 1, 3, 4);                            // as recorded
  expect_point(1, 0, h * (1 - 2), h * (1 + 2));        // rotated 45 deg: (c x - s y, s x + c y)
  expect_point(2, 1, 6, 8);                            // scaled by 2
  expect_point(3, 0, h * (2 - 4), h * (2 + 4));        // scaled, then rotated
  expect_point(4, 1, -3, 4);                           // mirrored
  expect_point(5, 0, h * (-1 - 2), h * (-1 + 2));      // mirrored, rotated
  expect_point(6, 1, -6, 8);                           // mirrored, scaled
  // States: speed and accel scale, the yaw rate flips with the mirror only.
  EXPECT_FLOAT_EQ(a.states[3 * 2], 10.0f);
  EXPECT_FLOAT_EQ(a.states[3 * 2 + 1], 1.0f);
  EXPECT_FLOAT_EQ(a.states[3 * 2 + 2], 0.1f);
  EXPECT_FLOAT_EQ(a.states[3 * 4 + 2], -0.1f);
  EXPECT_FLOAT_EQ(a.states[3 * 7], 10.0f);
}

TEST(Augment, OptionsAndStatesAreChecked) {
  AugmentOptions o;
  o.scales = {1.0};
  EXPECT_NE(o.validate().find("scales[0]"), std::string::npos);
  o.scales = {-2.0};
  EXPECT_NE(o.validate().find("> 0"), std::string::npos);
  o.scales = {};
  o.rotations_deg = {60.0};
  EXPECT_NE(o.validate().find("rotations_deg[0]"), std::string::npos);
  EXPECT_THROW(augment_futures(kOne, kState, o), InputError);
  EXPECT_THROW(augment_futures(kOne, std::vector<float>{1.0f, 2.0f}, {}), InputError);
}

TEST(Augment, WithSpeedsCarriesEachFuturesSpeed) {
  // Two one-point futures at 3 and 5 m/s; mirrored, and scaled by 2: variants in the order
  // {as is, mirrored} x {1, 2}, the speed doubled by the scale and kept by the mirror.
  const TrajectorySet two(2, 1, {1.0f, 4.0f, -2.0f, 6.0f});
  const std::vector<float> speeds = {3.0f, 5.0f};
  AugmentOptions o;
  o.mirror = true;
  o.scales = {2.0};
  const AugmentedSpeeds a = augment_with_speeds(two, speeds, o);
  ASSERT_EQ(a.futures.size(), 8u);
  EXPECT_EQ(a.speeds_mps, (std::vector<float>{3, 5, 6, 10, 3, 5, 6, 10}));
  EXPECT_EQ(a.futures.trajectory(2)[0], 2.0f);   // scaled
  EXPECT_EQ(a.futures.trajectory(2)[1], 8.0f);
  EXPECT_EQ(a.futures.trajectory(5)[0], 2.0f);   // mirrored: -(-2)
  EXPECT_EQ(a.futures.trajectory(7)[0], 4.0f);   // mirrored and scaled
  EXPECT_EQ(a.futures.trajectory(7)[1], 12.0f);
  const AugmentedSpeeds none = augment_with_speeds(two, speeds, {});
  EXPECT_EQ(none.futures.values(), two.values());
  EXPECT_EQ(none.speeds_mps, speeds);
  EXPECT_THROW(augment_with_speeds(two, std::vector<float>{3.0f}, o), InputError);
}

}  // namespace
}  // namespace covernet::trajset
