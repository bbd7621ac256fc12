// The Canvas drawn with cairo (the build has it: COVERNET_WITH_CAIRO, viz/CMakeLists.txt).
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::viz {

bool pictures_available() { return true; }

struct Canvas::Impl {
  cairo_surface_t* surface = nullptr;
  cairo_t* cr = nullptr;
  int width = 0, height = 0;
  ~Impl() {
    if (cr) cairo_destroy(cr);
    if (surface) cairo_surface_destroy(surface);
  }
  void set(Color c) const { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); }
  void set(const Stroke& s) const {
    set(s.color);
    cairo_set_line_width(cr, s.width_px);
    if (s.dashed) {
      const double dash[2] = {4.0 * s.width_px, 3.0 * s.width_px};
      cairo_set_dash(cr, dash, 2, 0.0);
    } else {
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }
  }
  void font(double size_px) const {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size_px);
  }
};

Canvas::Canvas(int width_px, int height_px, Color background) : impl_(std::make_unique<Impl>()) {
  if (width_px < 1 || height_px < 1 || width_px > 16384 || height_px > 16384) {
    throw std::invalid_argument("Canvas: " + std::to_string(width_px) + " x " +
                                std::to_string(height_px) + " px is outside 1..16384");
  }
  impl_->width = width_px;
  impl_->height = height_px;
  impl_->surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width_px, height_px);
  impl_->cr = cairo_create(impl_->surface);
  if (cairo_status(impl_->cr) != CAIRO_STATUS_SUCCESS) throw std::runtime_error("Canvas: cairo failed");
  cairo_set_line_join(impl_->cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(impl_->cr, CAIRO_LINE_CAP_ROUND);
  impl_->set(background);
  cairo_paint(impl_->cr);
}

Canvas::~Canvas() = default;
Canvas::Canvas(Canvas&&) noexcept = default;
Canvas& Canvas::operator=(Canvas&&) noexcept = default;

int Canvas::width() const { return impl_->width; }
int Canvas::height() const { return impl_->height; }

void Canvas::polyline(std::span<const Point> points_px, const Stroke& stroke) {
  if (points_px.size() < 2) return;
  cairo_t* cr = impl_->cr;
  cairo_new_path(cr);
  cairo_move_to(cr, points_px[0].x, points_px[0].y);
  for (std::size_t i = 1; i < points_px.size(); ++i) cairo_line_to(cr, points_px[i].x, points_px[i].y);
  impl_->set(stroke);
  cairo_stroke(cr);
}

void Canvas::line(Point a_px, Point b_px, const Stroke& stroke) {
  const Point both[2] = {a_px, b_px};
  polyline(both, stroke);
}

void Canvas::points(std::span<const Point> points_px, Color color, double radius_px) {
  cairo_t* cr = impl_->cr;
  impl_->set(color);
  for (const Point& p : points_px) {
    cairo_new_path(cr);
    cairo_arc(cr, p.x, p.y, radius_px, 0.0, 2.0 * std::numbers::pi);
    cairo_fill(cr);
  }
}

void Canvas::rectangle(Point top_left_px, double width_px, double height_px, Color fill) {
  cairo_new_path(impl_->cr);
  cairo_rectangle(impl_->cr, top_left_px.x, top_left_px.y, width_px, height_px);
  impl_->set(fill);
  cairo_fill(impl_->cr);
}

void Canvas::polygon(std::span<const Point> points_px, Color fill) {
  if (points_px.size() < 3) return;
  cairo_new_path(impl_->cr);
  cairo_move_to(impl_->cr, points_px[0].x, points_px[0].y);
  for (std::size_t i = 1; i < points_px.size(); ++i) cairo_line_to(impl_->cr, points_px[i].x, points_px[i].y);
  cairo_close_path(impl_->cr);
  impl_->set(fill);
  cairo_fill(impl_->cr);
}

void Canvas::rectangle_outline(Point top_left_px, double width_px, double height_px,
                               const Stroke& stroke) {
  cairo_new_path(impl_->cr);
  cairo_rectangle(impl_->cr, top_left_px.x, top_left_px.y, width_px, height_px);
  impl_->set(stroke);
  cairo_stroke(impl_->cr);
}

void Canvas::text(Point at_px, const std::string& text, Color color, double size_px, Anchor anchor,
                  Baseline baseline, double rotate_deg) {
  cairo_t* cr = impl_->cr;
  impl_->font(size_px);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  cairo_font_extents_t font;
  cairo_font_extents(cr, &font);
  const double dx = anchor == Anchor::kLeft ? 0.0 : anchor == Anchor::kCenter ? -ext.x_advance / 2 : -ext.x_advance;
  // Baselines from the font's ascent: kTop puts the top of capitals at y.
  const double dy = baseline == Baseline::kBottom ? 0.0
                    : baseline == Baseline::kTop  ? font.ascent * 0.8
                                                  : font.ascent * 0.4;
  cairo_save(cr);
  cairo_translate(cr, at_px.x, at_px.y);
  cairo_rotate(cr, -rotate_deg * std::numbers::pi / 180.0);
  cairo_move_to(cr, dx, dy);
  impl_->set(color);
  cairo_show_text(cr, text.c_str());
  cairo_restore(cr);
}

double Canvas::text_width(const std::string& text, double size_px) {
  impl_->font(size_px);
  cairo_text_extents_t ext;
  cairo_text_extents(impl_->cr, text.c_str(), &ext);
  return ext.x_advance;
}

void Canvas::legend(Point top_left_px, const std::vector<LegendEntry>& entries, double size_px) {
  if (entries.empty()) return;
  const double row = 1.5 * size_px, swatch = 2.2 * size_px, pad = 0.6 * size_px;
  double widest = 0.0;
  for (const LegendEntry& e : entries) widest = std::max(widest, text_width(e.label, size_px));
  const double w = pad + swatch + pad + widest + pad;
  const double h = pad + row * static_cast<double>(entries.size()) + pad * 0.5;
  rectangle(top_left_px, w, h, {1, 1, 1, 0.9});
  rectangle_outline(top_left_px, w, h, {colors::kGrey, 1.0});
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double y = top_left_px.y + pad + row * (static_cast<double>(i) + 0.5);
    const Point a{top_left_px.x + pad, y}, b{top_left_px.x + pad + swatch, y};
    line(a, b, {entries[i].color, 2.5});
    if (entries[i].marker) {
      const Point mid{(a.x + b.x) / 2, y};
      points({&mid, 1}, entries[i].color, 3.5);
    }
    text({b.x + pad, y}, entries[i].label, colors::kBlack, size_px, Anchor::kLeft, Baseline::kMiddle);
  }
}

namespace {
cairo_status_t write_to_stream(void* closure, const unsigned char* data, unsigned int length) {
  auto* out = static_cast<std::ostream*>(closure);
  out->write(reinterpret_cast<const char*>(data), length);
  return out->good() ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}
}  // namespace

void Canvas::save_png(const std::filesystem::path& path) const {
  cairo_surface_flush(impl_->surface);
  io::write_file_atomic(path, [&](std::ostream& out) {
    if (cairo_surface_write_to_png_stream(impl_->surface, write_to_stream, &out) != CAIRO_STATUS_SUCCESS) {
      throw InputError(located(path.string(), "could not encode the PNG"));
    }
  });
}

Color Canvas::pixel(int x, int y) const {
  if (x < 0 || y < 0 || x >= impl_->width || y >= impl_->height) {
    throw std::out_of_range("Canvas::pixel: outside the picture");
  }
  cairo_surface_flush(impl_->surface);
  const unsigned char* data = cairo_image_surface_get_data(impl_->surface);
  const int stride = cairo_image_surface_get_stride(impl_->surface);
  std::uint32_t v;
  std::memcpy(&v, data + y * stride + 4 * x, 4);  // premultiplied ARGB, native endian
  const double a = ((v >> 24) & 0xff) / 255.0;
  if (a == 0.0) return {0, 0, 0, 0};
  return {((v >> 16) & 0xff) / 255.0 / a, ((v >> 8) & 0xff) / 255.0 / a, (v & 0xff) / 255.0 / a, a};
}

}  // namespace covernet::viz
