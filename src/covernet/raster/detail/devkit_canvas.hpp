#pragma once
// The devkit's intermediate square canvas (utils.get_crops and the rasterizers' image
// sizes), shared by RasterOptions::validate and the parity path of the rasterizer.

#include <cmath>
#include <utility>

#include "covernet/raster/raster_options.hpp"

namespace covernet::raster::detail {

// Python's int() of a float (truncation towards zero), as the devkit sizes its images.
inline int py_int(double v) { return static_cast<int>(std::trunc(v)); }

// Side of the devkit's canvas: 2 * max(extent) metres, in metres and in pixels.
double canvas_side_m(const RasterOptions& p);
int canvas_side_px(const RasterOptions& p);
// utils.get_crops: the first column of the crop in the canvas, and one past its last.
std::pair<int, int> crop_cols(const RasterOptions& p, int side_px);

}  // namespace covernet::raster::detail
