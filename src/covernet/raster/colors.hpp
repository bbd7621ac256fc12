#pragma once
// The colour arithmetic of the devkit's input representation, replicated operation by
// operation in double so that drawn colours equal the devkit's bit for bit: Python's
// colorsys (3.11) HSV <-> RGB, agents.py fade_color / default_colors and
// static_layers.py color_by_yaw, plus the paper's saturation fade.
//
// RGB triples here are doubles on the devkit's 0..255 scale (the devkit draws these
// unrounded values into float64 canvases).

#include <array>
#include <optional>
#include <string_view>

#include "covernet/raster/raster_options.hpp"

namespace covernet::raster {

using Rgb = std::array<double, 3>;  // r, g, b on 0..255 (not rounded)
using Hsv = std::array<double, 3>;  // h in [0, 1), s in [0, 1], v on the scale of the RGB input

// colorsys.rgb_to_hsv / hsv_to_rgb, same operations in the same order.
Hsv rgb_to_hsv(const Rgb& rgb);
Rgb hsv_to_rgb(const Hsv& hsv);

// Python's float `a % b` (the result takes the sign of b).
double python_mod(double a, double b);

// The devkit's lowest HSV value of faded history (agents.py LOWEST_VALUE); the
// saturation fade uses the same floor for saturation.
inline constexpr double kLowestFade = 0.4;

// agents.py fade_color: step 0 is the oldest box, `total_steps` the present one (which
// keeps `color`). kValue: value rises linearly from 0.4 to the colour's own; kSaturation
// (the paper's text): saturation rises linearly from 0.4 * s to s, value kept — older
// boxes are paler (towards white), never darker.
Rgb fade_color(const Rgb& color, int step, int total_steps, FadeMode mode);

// The devkit's layer colours, spelled here only. Map layers (static_layers.py
// StaticLayerRasterizer's default colours, in its drawing order); lanes and lane
// connectors have no fixed colour: color_by_yaw below.
inline constexpr Rgb kDrivableAreaColor{255.0, 255.0, 255.0};  // white
inline constexpr Rgb kPedCrossingColor{119.0, 136.0, 153.0};   // light slate grey
inline constexpr Rgb kWalkwayColor{0.0, 0.0, 255.0};           // blue
// Agents (agents.py AgentBoxesWithFadedHistory: the target, then default_colors).
inline constexpr Rgb kTargetAgentColor{255.0, 0.0, 0.0};  // red
inline constexpr Rgb kVehicleColor{255.0, 255.0, 0.0};    // yellow
inline constexpr Rgb kObjectColor{204.0, 0.0, 204.0};     // violet
inline constexpr Rgb kHumanColor{255.0, 153.0, 51.0};     // orange: pedestrians and animals

// agents.py default_colors: 'vehicle' kVehicleColor, 'object' kObjectColor, 'human' or
// 'animal' kHumanColor (tested in that order, as substrings); nullopt for anything else
// (the devkit raises ValueError).
std::optional<Rgb> default_agent_color(std::string_view category_name);

// static_layers.py color_by_yaw: hue = (angle_diff(agent, lane) + pi) / (2 pi), full
// saturation and value: lanes along the agent's heading are cyan-blue (hue 0.5), opposite
// ones red.
Rgb color_by_yaw(double agent_yaw_rad, double lane_yaw_rad);

// helper.py angle_of_rotation: the angle (rad) that turns `yaw_rad` onto +y.
double angle_of_rotation(double yaw_rad);
// static_layers.py correct_yaw.
double correct_yaw(double yaw_rad);

// The 8-bit value the devkit ends with for an unrotated interior pixel of colour c:
// numpy's astype('uint8') truncation.
constexpr std::array<unsigned char, 3> truncate_to_u8(const Rgb& c) {
  auto t = [](double v) { return static_cast<unsigned char>(v <= 0.0 ? 0.0 : v >= 255.0 ? 255.0 : v); };
  return {t(c[0]), t(c[1]), t(c[2])};
}

}  // namespace covernet::raster
