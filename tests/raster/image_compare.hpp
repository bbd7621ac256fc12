#pragma once
// Pixel comparison of two rasters of the same size.

#include <gtest/gtest.h>

#include <cstdlib>

#include "covernet/raster/rasterizer.hpp"

namespace covernet::testing {

struct ImageComparison {
  double identical_fraction = 0.0;  // pixels with all three channels equal
  double mean_abs_diff = 0.0;       // mean |a - b| over every channel of every pixel
  std::size_t differing_pixels = 0;  // pixels with some channel unequal
  int first_row = -1, first_col = -1;  // the first of them in row-major order (-1: none)
};

inline ImageComparison compare_images(const raster::Image& a, const raster::Image& b) {
  EXPECT_EQ(a.rows, b.rows);
  EXPECT_EQ(a.cols, b.cols);
  ImageComparison c;
  if (a.rgb.size() != b.rgb.size() || a.rgb.empty()) return c;
  std::size_t same = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < a.rgb.size(); i += 3) {
    bool eq = true;
    for (int k = 0; k < 3; ++k) {
      const int d = std::abs(int(a.rgb[i + k]) - int(b.rgb[i + k]));
      sum += d;
      eq = eq && d == 0;
    }
    same += eq;
    if (!eq && c.differing_pixels++ == 0) {
      c.first_row = static_cast<int>(i / 3 / a.cols);
      c.first_col = static_cast<int>(i / 3 % a.cols);
    }
  }
  c.identical_fraction = double(same) / double(a.rgb.size() / 3);
  c.mean_abs_diff = sum / double(a.rgb.size());
  return c;
}

}  // namespace covernet::testing
