#pragma once
// Sutherland-Hodgman clipping of one polygon ring against an axis-aligned box. A ring
// that leaves and re-enters the box comes back as one ring with (zero-area) runs along
// the box's edges where shapely would return separate pieces: filled with OpenCV's
// scanline fill the pixels strictly inside the box are the same, so callers put the box
// edges where no pixel they keep is decided (outside the image or crop).

#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::raster::detail {

// `out` (cleared first) receives `ring` clipped to [x_min, x_max] x [y_min, y_max]; empty
// when nothing of it is inside. `ring` is not closed (first != last).
void clip_ring_to_box(const std::vector<geometry::Vec2>& ring, double x_min, double y_min, double x_max,
                      double y_max, std::vector<geometry::Vec2>& out);

}  // namespace covernet::raster::detail
