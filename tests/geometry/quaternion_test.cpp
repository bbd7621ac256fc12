#include "covernet/geometry/quaternion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace covernet::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(QuaternionYaw, RecoversYawAboutZ) {
  for (double yaw : {0.0, 0.3, -1.2, kPi / 2, -kPi / 2, 3.0, -3.0}) {
    EXPECT_NEAR(quaternion_yaw(Quaternion::from_yaw(yaw)), yaw, 1e-12) << yaw;
  }
}

TEST(QuaternionYaw, MatchesHandComputedNuScenesRotation) {
  // A scene-0103 annotation: [w, x, y, z] = [0.96874572, 0, 0, -0.24805590];
  // yaw = 2 atan2(z, w) for a pure z rotation.
  const Quaternion q{0.9687457208122074, 0.0, 0.0, -0.24805589774894815};
  EXPECT_NEAR(quaternion_yaw(q), 2.0 * std::atan2(-0.24805589774894815, 0.9687457208122074), 1e-12);
}

TEST(QuaternionYaw, IgnoresScaleAndProjectsPitchedRotations) {
  // Scaling does not change the rotation.
  const Quaternion half = Quaternion::from_yaw(0.7);
  EXPECT_NEAR(quaternion_yaw({2 * half.w, 2 * half.x, 2 * half.y, 2 * half.z}), 0.7, 1e-12);
  // A yaw of 0.5 followed by a pitch of 0.2 keeps yaw 0.5: the devkit measures the
  // heading of the rotated x axis projected on the ground.
  const double c = std::cos(0.5 / 2), s = std::sin(0.5 / 2);
  const double cp = std::cos(0.2 / 2), sp = std::sin(0.2 / 2);
  // q = q_yaw * q_pitch (pitch about the body y axis).
  const Quaternion q{c * cp, -s * sp, c * sp, s * cp};
  EXPECT_NEAR(quaternion_yaw(q), 0.5, 1e-12);
}

TEST(QuaternionYaw, RejectsZeroQuaternion) {
  EXPECT_THROW(quaternion_yaw({0, 0, 0, 0}), std::invalid_argument);
  EXPECT_THROW(quaternion_yaw({NAN, 0, 0, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace covernet::geometry
