// The devkit's colour arithmetic against values computed by hand (and by Python's
// colorsys, whose operations these replicate).

#include "covernet/raster/colors.hpp"

#include <gtest/gtest.h>

#include <array>
#include <numbers>

namespace {

using namespace covernet::raster;
constexpr double kPi = std::numbers::pi;

TEST(RasterColors, ColorsysRoundTrips) {
  // colorsys.rgb_to_hsv(255, 153, 51) == (1/12, 0.8, 255); (204, 0, 204) -> hue 5/6.
  const Hsv orange = rgb_to_hsv({255, 153, 51});
  EXPECT_DOUBLE_EQ(orange[0], 1.0 / 12);
  EXPECT_DOUBLE_EQ(orange[1], 0.8);
  EXPECT_EQ(orange[2], 255);
  EXPECT_DOUBLE_EQ(rgb_to_hsv({204, 0, 204})[0], 5.0 / 6);
  EXPECT_EQ(rgb_to_hsv({7, 7, 7}), (Hsv{0, 0, 7}));
  // colorsys.hsv_to_rgb(1/12, 0.8, 102) == (102, 61.2, 20.4) (to rounding).
  const Rgb back = hsv_to_rgb({orange[0], orange[1], 102.0});
  EXPECT_DOUBLE_EQ(back[0], 102.0);
  EXPECT_NEAR(back[1], 61.2, 1e-12);
  EXPECT_NEAR(back[2], 20.4, 1e-12);
  EXPECT_EQ(hsv_to_rgb({0.5, 1, 1}), (Rgb{0, 1, 1}));
  EXPECT_EQ(hsv_to_rgb({1.0, 1, 1}), (Rgb{1, 0, 0}));  // i = 6 wraps to 0
  EXPECT_EQ(python_mod(-1.0 / 6, 1.0), 1.0 - 1.0 / 6);
}

TEST(RasterColors, FadeValueIsTheDevkitsAndSaturationThePapers) {
  // agents.fade_color((255, 255, 0), step, 2): value 0.4, 0.7, then the colour itself.
  EXPECT_EQ(fade_color({255, 255, 0}, 0, 2, FadeMode::kValue), (Rgb{102, 102, 0}));
  EXPECT_EQ(fade_color({255, 255, 0}, 1, 2, FadeMode::kValue), (Rgb{178.5, 178.5, 0}));
  EXPECT_EQ(fade_color({255, 255, 0}, 2, 2, FadeMode::kValue), (Rgb{255, 255, 0}));
  // Violet's value is 204: the ramp runs 0.4 -> 0.8 of 255.
  EXPECT_NEAR(fade_color({204, 0, 204}, 0, 1, FadeMode::kValue)[0], 102.0, 1e-12);
  // Saturation: 0.4 x the colour's own at the oldest step, value kept (paler, not darker).
  EXPECT_EQ(fade_color({255, 0, 0}, 0, 2, FadeMode::kSaturation), (Rgb{255, 153, 153}));
  const Rgb orange_old = fade_color({255, 153, 51}, 0, 3, FadeMode::kSaturation);  // s 0.32
  EXPECT_EQ(orange_old[0], 255);
  EXPECT_NEAR(orange_old[2], 255 * (1 - 0.32), 1e-9);
  EXPECT_EQ(fade_color({255, 153, 51}, 3, 3, FadeMode::kSaturation), (Rgb{255, 153, 51}));
}

TEST(RasterColors, LayerColoursAreTheDevkits) {
  // static_layers.py: [(255, 255, 255), (119, 136, 153), (0, 0, 255)]; agents.py: the
  // target (255, 0, 0).
  EXPECT_EQ(kDrivableAreaColor, (Rgb{255, 255, 255}));
  EXPECT_EQ(kPedCrossingColor, (Rgb{119, 136, 153}));
  EXPECT_EQ(kWalkwayColor, (Rgb{0, 0, 255}));
  EXPECT_EQ(kTargetAgentColor, (Rgb{255, 0, 0}));
  EXPECT_EQ(truncate_to_u8(kPedCrossingColor), (std::array<unsigned char, 3>{119, 136, 153}));
  EXPECT_EQ(truncate_to_u8({127.5, -3.0, 300.0}), (std::array<unsigned char, 3>{127, 0, 255}));
}

TEST(RasterColors, AgentCategories) {
  EXPECT_EQ(default_agent_color("vehicle.bus.rigid"), (Rgb{255, 255, 0}));
  EXPECT_EQ(default_agent_color("movable_object.trafficcone"), (Rgb{204, 0, 204}));
  EXPECT_EQ(default_agent_color("static_object.bicycle_rack"), (Rgb{204, 0, 204}));
  EXPECT_EQ(default_agent_color("human.pedestrian.adult"), (Rgb{255, 153, 51}));
  EXPECT_EQ(default_agent_color("animal"), (Rgb{255, 153, 51}));
  EXPECT_EQ(default_agent_color("flat.driveable_surface"), std::nullopt);
}

TEST(RasterColors, LaneHueByRelativeHeading) {
  // Same heading: hue 1/2 (cyan); opposite: hue 0 or 1 (red); lane 90 degrees to the
  // left of the agent: angle_diff = -pi/2, hue 1/4.
  EXPECT_EQ(color_by_yaw(0.3, 0.3), (Rgb{0, 255, 255}));
  EXPECT_EQ(color_by_yaw(0.0, kPi), (Rgb{255, 0, 0}));
  const Rgb left = color_by_yaw(0.0, kPi / 2);
  EXPECT_DOUBLE_EQ(left[0], 127.5);
  EXPECT_EQ(left[1], 255);
  EXPECT_EQ(left[2], 0);
}

TEST(RasterColors, RotationAngles) {
  // angle_of_rotation turns a heading onto +y: east (0) by +90 degrees, north by 0.
  EXPECT_DOUBLE_EQ(angle_of_rotation(0.0), kPi / 2);
  EXPECT_DOUBLE_EQ(angle_of_rotation(kPi / 2), 0.0);
  EXPECT_DOUBLE_EQ(angle_of_rotation(-kPi / 2), kPi);
  EXPECT_DOUBLE_EQ(correct_yaw(0.0), -kPi);
  EXPECT_DOUBLE_EQ(correct_yaw(1.0), kPi - 1.0);
  EXPECT_EQ(truncate_to_u8({178.5, 255.0000001, -0.0}), (std::array<unsigned char, 3>{178, 255, 0}));
}

}  // namespace
