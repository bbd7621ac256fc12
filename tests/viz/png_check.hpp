#pragma once
// Reads a PNG back with cairo and summarises it, for tests that pictures are real:
// size, number of distinct colours, fraction of pixels that differ from the background.

#include <cairo.h>

#include <cstdint>
#include <cstring>
#include <set>
#include <string>

namespace covernet::viz::testing {

struct PngSummary {
  bool decoded = false;
  int width = 0, height = 0;
  std::size_t distinct_colors = 0;
  double non_background_fraction = 0.0;  // background: the top-left pixel's colour
};

inline PngSummary read_png_summary(const std::string& path) {
  PngSummary s;
  cairo_surface_t* surface = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(surface);
    return s;
  }
  s.decoded = true;
  s.width = cairo_image_surface_get_width(surface);
  s.height = cairo_image_surface_get_height(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  const unsigned char* data = cairo_image_surface_get_data(surface);
  std::set<std::uint32_t> colors;
  std::uint32_t background;
  std::memcpy(&background, data, 4);
  std::size_t different = 0;
  for (int y = 0; y < s.height; ++y) {
    for (int x = 0; x < s.width; ++x) {
      std::uint32_t v;
      std::memcpy(&v, data + y * stride + 4 * x, 4);
      colors.insert(v);
      different += v != background;
    }
  }
  s.distinct_colors = colors.size();
  s.non_background_fraction = static_cast<double>(different) / (static_cast<double>(s.width) * s.height);
  cairo_surface_destroy(surface);
  return s;
}

}  // namespace covernet::viz::testing
