// The Canvas of a build without cairo (COVERNET_WITH_CAIRO=OFF, or libcairo2-dev not
// found): it cannot be made, and says why, so that no caller writes an empty picture and
// calls it done. A Canvas never exists here, so the members below are never reached on
// one; they are defined because the class declares them.
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::viz {

namespace {
[[noreturn]] void no_cairo() {
  throw InputError(std::string("viz: ") + kNoPicturesReason + "; install libcairo2-dev and rebuild");
}
}  // namespace

bool pictures_available() { return false; }

struct Canvas::Impl {};

Canvas::Canvas(int width_px, int height_px, Color) {
  if (width_px < 1 || height_px < 1 || width_px > 16384 || height_px > 16384) {
    throw std::invalid_argument("Canvas: " + std::to_string(width_px) + " x " + std::to_string(height_px) +
                                " px is outside 1..16384");
  }
  no_cairo();
}
Canvas::~Canvas() = default;
Canvas::Canvas(Canvas&&) noexcept = default;
Canvas& Canvas::operator=(Canvas&&) noexcept = default;

int Canvas::width() const { no_cairo(); }
int Canvas::height() const { no_cairo(); }
void Canvas::polyline(std::span<const Point>, const Stroke&) { no_cairo(); }
void Canvas::line(Point, Point, const Stroke&) { no_cairo(); }
void Canvas::points(std::span<const Point>, Color, double) { no_cairo(); }
void Canvas::rectangle(Point, double, double, Color) { no_cairo(); }
void Canvas::polygon(std::span<const Point>, Color) { no_cairo(); }
void Canvas::rectangle_outline(Point, double, double, const Stroke&) { no_cairo(); }
void Canvas::text(Point, const std::string&, Color, double, Anchor, Baseline, double) { no_cairo(); }
double Canvas::text_width(const std::string&, double) { no_cairo(); }
void Canvas::legend(Point, const std::vector<LegendEntry>&, double) { no_cairo(); }
void Canvas::save_png(const std::filesystem::path&) const { no_cairo(); }
Color Canvas::pixel(int, int) const { no_cairo(); }

}  // namespace covernet::viz
