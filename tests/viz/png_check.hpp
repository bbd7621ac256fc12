#pragma once
// Reads a PNG back and summarises it, for tests that pictures are real: size, number of
// distinct colours, fraction of pixels that differ from the background. Read with
// raster::read_png (covernet's decoder, as RGB; alpha dropped), not with cairo, so that
// the check is not the writer reading itself back.

#include <cstdint>
#include <set>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/raster/png.hpp"

namespace covernet::viz::testing {

struct PngSummary {
  bool decoded = false;
  int width = 0, height = 0;
  std::size_t distinct_colors = 0;
  double non_background_fraction = 0.0;  // background: the top-left pixel's colour
};

inline PngSummary read_png_summary(const std::string& path) {
  PngSummary s;
  raster::Image image;
  try {
    image = raster::read_png(path);
  } catch (const InputError&) {
    return s;
  }
  s.decoded = true;
  s.width = image.cols;
  s.height = image.rows;
  auto pixel = [&](std::size_t i) {
    const std::uint8_t* p = image.rgb.data() + 3 * i;
    return static_cast<std::uint32_t>(p[0]) << 16 | static_cast<std::uint32_t>(p[1]) << 8 | p[2];
  };
  std::set<std::uint32_t> colors;
  const std::uint32_t background = pixel(0);
  std::size_t different = 0;
  const std::size_t n = static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t v = pixel(i);
    colors.insert(v);
    different += v != background;
  }
  s.distinct_colors = colors.size();
  s.non_background_fraction = static_cast<double>(different) / static_cast<double>(n);
  return s;
}

}  // namespace covernet::viz::testing
