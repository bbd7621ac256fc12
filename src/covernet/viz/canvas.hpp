#pragma once
// PNG pictures with cairo: a Canvas in pixel coordinates (origin top left, +x right,
// +y down), a WorldToPixel transform for pictures in metres (agent frame: +y forward is
// up on the page), polylines, points, text and a legend, saved atomically (temporary
// file, then rename). Colours are RGBA in [0, 1].
//
// Deliberately small: plots (plot.hpp) and trajectory-set pictures (trajset_picture.hpp)
// are built from these calls, and so can pictures of predictions.

#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace covernet::viz {

struct Color {
  double r = 0.0, g = 0.0, b = 0.0, a = 1.0;
};

namespace colors {
inline constexpr Color kWhite{1, 1, 1, 1};
inline constexpr Color kBlack{0, 0, 0, 1};
inline constexpr Color kGrey{0.55, 0.55, 0.55, 1};
inline constexpr Color kLightGrey{0.88, 0.88, 0.88, 1};
inline constexpr Color kRed{0.84, 0.15, 0.16, 1};     // target agent (devkit red)
inline constexpr Color kBlue{0.12, 0.47, 0.71, 1};
inline constexpr Color kOrange{1.0, 0.50, 0.05, 1};
inline constexpr Color kGreen{0.17, 0.63, 0.17, 1};
}  // namespace colors

// The i-th colour of a categorical palette (matplotlib's tab10), for series.
Color palette(std::size_t i);
// A colour along a perceptual ramp (viridis-like), t in [0, 1], for many elements.
Color ramp(double t);

struct Point {
  double x = 0.0, y = 0.0;
};

enum class Anchor { kLeft, kCenter, kRight };      // horizontal text anchor
enum class Baseline { kTop, kMiddle, kBottom };    // vertical text anchor

struct Stroke {
  Color color = colors::kBlack;
  double width_px = 1.0;
  bool dashed = false;
};

struct LegendEntry {
  std::string label;
  Color color;
  bool marker = false;  // draw a dot on the swatch line
};

// Whether this build draws pictures: cairo was found when it was configured
// (COVERNET_WITH_CAIRO). Without it, constructing a Canvas throws InputError saying so;
// callers with optional pictures (the experiment's report) ask first and leave them out.
bool pictures_available();

// Why a build has no pictures, for every message that refuses or leaves them out (the
// caller adds what to do instead).
inline constexpr const char* kNoPicturesReason =
    "this build of covernet has no cairo (configured with COVERNET_WITH_CAIRO=OFF, or libcairo2-dev was not "
    "found), so it draws no pictures";

class Canvas {
 public:
  // Throws std::invalid_argument unless 1 <= width, height <= 16384; InputError when the
  // build has no cairo (pictures_available()).
  Canvas(int width_px, int height_px, Color background = colors::kWhite);
  ~Canvas();
  Canvas(Canvas&&) noexcept;
  Canvas& operator=(Canvas&&) noexcept;
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  int width() const;
  int height() const;

  void polyline(std::span<const Point> points_px, const Stroke& stroke);
  void line(Point a_px, Point b_px, const Stroke& stroke);
  // Filled discs.
  void points(std::span<const Point> points_px, Color color, double radius_px);
  void rectangle(Point top_left_px, double width_px, double height_px, Color fill);
  // A filled closed polygon (non-zero winding); fewer than 3 points draw nothing.
  void polygon(std::span<const Point> points_px, Color fill);
  void rectangle_outline(Point top_left_px, double width_px, double height_px, const Stroke& stroke);
  // Sans-serif text at `at_px`; `rotate_deg` turns it counter-clockwise (90: reads upwards).
  void text(Point at_px, const std::string& text, Color color, double size_px,
            Anchor anchor = Anchor::kLeft, Baseline baseline = Baseline::kBottom,
            double rotate_deg = 0.0);
  // Width in px of `text` at `size_px`.
  double text_width(const std::string& text, double size_px);
  // A boxed legend with its top-left corner at `top_left_px`: one row per entry.
  void legend(Point top_left_px, const std::vector<LegendEntry>& entries, double size_px = 14.0);

  // Writes the picture as PNG, atomically; InputError naming `path` when it cannot.
  void save_png(const std::filesystem::path& path) const;
  // RGBA of pixel (x, y), for tests.
  Color pixel(int x, int y) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// An axis-aligned map from a world rectangle (metres, +y up) onto a pixel rectangle,
// with equal scale on both axes when `equal_aspect` (the world rectangle is grown to fit,
// centred).
class WorldToPixel {
 public:
  WorldToPixel(double x_min, double x_max, double y_min, double y_max, double left_px,
               double top_px, double right_px, double bottom_px, bool equal_aspect);
  Point operator()(Point world) const;
  Point operator()(double x, double y) const { return (*this)({x, y}); }
  double x_min() const { return x_min_; }
  double x_max() const { return x_max_; }
  double y_min() const { return y_min_; }
  double y_max() const { return y_max_; }
  double px_per_unit_x() const { return sx_; }
  double px_per_unit_y() const { return sy_; }

 private:
  double x_min_, x_max_, y_min_, y_max_;
  double left_, bottom_;
  double sx_, sy_;
};

// "Nice" tick values (1, 2, 5 x 10^k steps) covering [lo, hi] with about `target` ticks.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);
// A tick label without trailing zeros ("0.5", "2", "1e+04" for huge values).
std::string tick_label(double value);

}  // namespace covernet::viz
