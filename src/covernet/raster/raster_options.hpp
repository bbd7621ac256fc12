#pragma once
// What a raster is: its extent around the agent, its resolution, the history it shows and
// how that history fades. A plain value type with no map or table behind it, so that
// configs (covernet/config) and colours (colors.hpp) can name it without the rasterizer.

#include <optional>
#include <string>
#include <string_view>

namespace covernet::raster {

// How history fades with age: `kValue` lowers the HSV value (the devkit), `kSaturation`
// lowers the saturation (the paper's text).
enum class FadeMode { kValue, kSaturation };
std::optional<FadeMode> parse_fade_mode(std::string_view text);  // "value" | "saturation"
std::string_view fade_mode_name(FadeMode mode);

// Config files spell these resolution_m, meters_ahead, meters_behind, meters_left,
// meters_right (docs/training.md); the names here say their units.
struct RasterOptions {
  double resolution_m_per_px = 0.1;
  double ahead_m = 40.0, behind_m = 10.0;
  double left_m = 25.0, right_m = 25.0;
  double history_s = 1.0;  // seconds of faded history (devkit default)
  FadeMode fade = FadeMode::kSaturation;
  bool devkit_parity = false;

  int rows() const;  // Python int() of (ahead + behind) / resolution: 500 at the defaults
  int cols() const;  // Python int() of (left + right) / resolution: 500 at the defaults
  // Empty when usable, else the field (as config files spell it), its value and the rule.
  std::string validate() const;
};

}  // namespace covernet::raster
