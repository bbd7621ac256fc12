#pragma once
// cv::fillPoly on a window of a canvas that is never allocated.
//
// The devkit's drivable-area mask is cv2.fillPoly over a whole map at 10 px/m (boston-
// seaport: 21181 x 29795 pixels, 631 MB as uint8). Translating integer vertices does not
// change what OpenCV fills, but OpenCV clips to the image it draws into, and that
// clipping does change pixels: an edge line that leaves the image is drawn by Bresenham
// from its rounded clip point, and a polygon edge's slope is taken from the clipped end
// points. So rendering a tile with cv::fillPoly into a tile-sized image would differ from
// the whole mask near every edge that crosses the tile's border.
//
// fill_poly_window instead follows OpenCV 4.6's fillPoly (LINE_8, shift 0, no offset:
// imgproc/src/drawing.cpp CollectPolyEdges + FillEdgeCollection) with the clipping made
// against the whole canvas, exactly as cv::fillPoly on that canvas would, and writes only
// the pixels that fall in the window. The edge lines are OpenCV's own LineIterator over
// the canvas size, so the only ported part is the scan-line fill, whose arithmetic is
// integer and translation-exact. tests/eval/fill_poly_window_test.cpp checks it against
// the linked cv::fillPoly on whole canvases (Debian 12's 4.6.0, the devkit's python3-opencv
// too; OpenCV 4.7 changed how edges leaving the image are sloped, and that test fails
// against it).

#include <cstdint>
#include <span>
#include <vector>

namespace covernet::eval {

// An integer pixel lattice point: x = column, y = row (OpenCV's cv::Point order).
struct LatticePoint {
  std::int32_t x = 0, y = 0;
};

// A rectangle of the canvas: rows [row0, row0 + rows), columns [col0, col0 + cols).
struct PixelWindow {
  std::int64_t row0 = 0, col0 = 0, rows = 0, cols = 0;
};

// What cv::fillPoly(canvas, contours, value) (lineType LINE_8, shift 0) does to the
// pixels of `window`, for a canvas of canvas_rows x canvas_cols: `out` holds the window
// row-major (window.rows * window.cols bytes) and is updated in place (pixels the call
// does not touch keep their value, as in OpenCV). Contours are filled together, even-odd
// among them, as one fillPoly call fills them; a contour may repeat its first point.
void fill_poly_window(std::span<const std::vector<LatticePoint>> contours, std::int32_t canvas_rows,
                      std::int32_t canvas_cols, const PixelWindow& window, std::uint8_t value,
                      std::uint8_t* out);

}  // namespace covernet::eval
