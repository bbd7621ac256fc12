// The speed knots and the profile table behind dynamic sets' materialisation.

#include "covernet/trajset/detail/profile_table.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/trajset/control_profiles.hpp"

namespace covernet::trajset::detail {
namespace {

TEST(ProfileTable, SpeedKnots) {
  // n = 4: 0, 0.25, .., 1.75 (knots 0..7), then 2, 2.5, 3, 3.5 (8..11), 4, 5, 6, 7, 8, 10 ..
  EXPECT_EQ(knot_speed(7, 4), 1.75);
  EXPECT_EQ(knot_speed(8, 4), 2.0);
  EXPECT_EQ(knot_speed(11, 4), 3.5);
  EXPECT_EQ(knot_speed(12, 4), 4.0);
  EXPECT_EQ(knot_speed(13, 4), 5.0);
  EXPECT_EQ(knot_speed(17, 4), 10.0);
  EXPECT_EQ(speed_knot(0.0f, 4).knot, 0u);
  EXPECT_EQ(speed_knot(0.0f, 4).weight, 0.0f);
  EXPECT_EQ(speed_knot(1.875f, 4).knot, 7u);
  EXPECT_EQ(speed_knot(1.875f, 4).weight, 0.5f);
  EXPECT_EQ(speed_knot(2.0f, 4).knot, 8u);
  EXPECT_EQ(speed_knot(2.0f, 4).weight, 0.0f);
  EXPECT_EQ(speed_knot(5.75f, 4).knot, 13u);
  EXPECT_EQ(speed_knot(5.75f, 4).weight, 0.75f);
  EXPECT_EQ(speed_knot(9.0f, 4).knot, 16u);
  EXPECT_EQ(speed_knot(9.0f, 4).weight, 0.5f);
  // Every speed lies in its knot interval.
  for (float v = 0.0f; v < 40.0f; v += 0.0137f) {
    const SpeedKnot k = speed_knot(v, 64);
    ASSERT_LE(knot_speed(k.knot, 64), v);
    ASSERT_GT(knot_speed(k.knot + 1, 64), v);
  }
  DynamicSetModel model;
  model.speed_knots_per_octave = 48;
  EXPECT_NE(model.validate().find("speed_knots_per_octave"), std::string::npos);
}

TEST(ProfileTable, HoldsTheIntegrationsMirrorsIncluded) {
  // The table copies left turns from right turns (x negated): they must equal the
  // integration itself, value for value.
  const auto profiles = make_control_profiles(ControlGridOptions{});
  DynamicSetModel model;
  const std::vector<float> speeds = {0.0f, 0.4f, 1.1f, 3.7f, 9.2f, 17.5f};
  const ProfileTable table(model, profiles, speeds);
  std::size_t compared = 0;
  for (float v : speeds) {
    const std::size_t k = speed_knot(v, model.speed_knots_per_octave).knot;
    for (std::size_t knot : {k, k + 1}) {
      ASSERT_TRUE(table.has_knot(knot));
      for (std::size_t p = 0; p < profiles.size(); ++p) {
        const TrajectorySet direct =
            bicycle_trajectory(model.bicycle, profiles[p], knot_speed(knot, model.speed_knots_per_octave));
        const float* planar = table.knot_trajectory(p, knot);
        for (std::size_t t = 0; t < 12; ++t) {
          ASSERT_EQ(planar[t], direct.trajectory(0)[2 * t]) << "profile " << p << " knot " << knot;
          ASSERT_EQ(planar[12 + t], direct.trajectory(0)[2 * t + 1]) << "profile " << p << " knot " << knot;
          // Bits too: a mirrored 0 is +0, as integrated (at rest at 0 m/s).
          ASSERT_EQ(std::signbit(planar[t]), std::signbit(direct.trajectory(0)[2 * t])) << "profile " << p;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 12u * profiles.size());
}

TEST(ProfileTable, RefusesBadSpeedsAndModels) {
  const std::vector<ControlProfile> profiles = {ControlProfile::constant(0.0, 0.0)};
  const std::vector<float> negative = {1.0f, -0.5f};
  EXPECT_THROW(ProfileTable(DynamicSetModel{}, profiles, negative), InputError);
  DynamicSetModel model;
  model.speed_knots_per_octave = 3;
  try {
    ProfileTable(model, profiles, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "DynamicSetModel: speed_knots_per_octave = 3: must be a power of two in [1, 4096]");
  }
}

}  // namespace
}  // namespace covernet::trajset::detail
