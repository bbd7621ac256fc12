#include "covernet/geometry/pose2.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace covernet::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(0.0), 0.0, 1e-15);
  EXPECT_NEAR(wrap_angle(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(kPi), -kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(10 * kPi + 0.25), 0.25, 1e-9);
}

TEST(Vec2, Arithmetic) {
  const Vec2 a{3, 4}, b{1, -1};
  EXPECT_EQ(a + b, (Vec2{4, 3}));
  EXPECT_EQ(a - b, (Vec2{2, 5}));
  EXPECT_EQ(2.0 * a, (Vec2{6, 8}));
  EXPECT_DOUBLE_EQ(a.norm(), 5.0);
}

}  // namespace
}  // namespace covernet::geometry
