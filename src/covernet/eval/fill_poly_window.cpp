#include "covernet/eval/fill_poly_window.hpp"

#include <algorithm>
#include <climits>
#include <cstring>
#include <opencv2/imgproc.hpp>

namespace covernet::eval {

namespace {

constexpr int kShift = 16;  // OpenCV's XY_SHIFT: edge x in 16.16 fixed point
constexpr std::int64_t kOne = std::int64_t{1} << kShift;

// OpenCV's PolyEdge: rows [y0, y1), x (fixed point) at row y0, dx per row.
struct Edge {
  std::int64_t y0 = 0, y1 = 0, x = 0, dx = 0;
};

bool window_meets(const PixelWindow& w, std::int64_t r0, std::int64_t r1, std::int64_t c0, std::int64_t c1) {
  return r1 >= w.row0 && r0 < w.row0 + w.rows && c1 >= w.col0 && c0 < w.col0 + w.cols;
}

void put(const PixelWindow& w, std::int64_t row, std::int64_t col, std::uint8_t value, std::uint8_t* out) {
  const std::int64_t r = row - w.row0, c = col - w.col0;
  if (r >= 0 && r < w.rows && c >= 0 && c < w.cols) out[r * w.cols + c] = value;
}

// drawing.cpp Line(img, t0, t1, color, 8): the 8-connected line, clipped to the canvas by
// OpenCV's own LineIterator (so its rounding at the canvas border is OpenCV's).
void draw_line(cv::Point t0, cv::Point t1, cv::Size canvas, const PixelWindow& w, std::uint8_t value,
               std::uint8_t* out) {
  // The pixels lie within the end points' box (clipping only shortens the line); one
  // pixel of slack for the clip point's rounding.
  if (!window_meets(w, std::min(t0.y, t1.y) - 1, std::max(t0.y, t1.y) + 1, std::min(t0.x, t1.x) - 1,
                    std::max(t0.x, t1.x) + 1)) {
    return;
  }
  cv::LineIterator it(canvas, t0, t1, 8, /*leftToRight=*/true);
  for (int i = 0; i < it.count; ++i, ++it) {
    const cv::Point p = it.pos();
    put(w, p.y, p.x, value, out);
  }
}

// drawing.cpp CollectPolyEdges (shift 0, offset 0, line_type 8): draws each edge's line
// and collects its PolyEdge.
void collect_edges(const std::vector<LatticePoint>& v, cv::Size canvas, const PixelWindow& w, std::uint8_t value,
                   std::uint8_t* out, std::vector<Edge>& edges) {
  if (v.empty()) return;
  cv::Point2l pt0(std::int64_t{v.back().x} << kShift, v.back().y);
  for (const LatticePoint& q : v) {
    const cv::Point2l pt1(std::int64_t{q.x} << kShift, q.y);
    const cv::Point2l t0((pt0.x + (kOne >> 1)) >> kShift, pt0.y), t1((pt1.x + (kOne >> 1)) >> kShift, pt1.y);
    draw_line(cv::Point(t0), cv::Point(t1), canvas, w, value, out);

    if (pt0.y != pt1.y) {
      // OpenCV 4.6 takes the slope from the unclipped end points (later versions use
      // the clipped ones; tests/eval/fill_poly_window_test.cpp tells which one is linked).
      Edge e;
      e.dx = (pt1.x - pt0.x) / (pt1.y - pt0.y);
      if (pt0.y < pt1.y) {
        e.y0 = pt0.y;
        e.y1 = pt1.y;
        e.x = pt0.x;
      } else {
        e.y0 = pt1.y;
        e.y1 = pt0.y;
        e.x = pt1.x;
      }
      edges.push_back(e);
    }
    pt0 = pt1;
  }
}

// drawing.cpp FillEdgeCollection, for the window's rows only. OpenCV walks every row from
// the top edge down, adding dx to each active edge per row and filling between pairs of
// active edges in x order; since the additions are exact integers, an edge's x at row y is
// x + (y - y0) dx, and the spans of a row depend only on the sorted x of its active edges
// (the number of active edges of closed contours is even, so every edge is in a pair).
void fill_edges(const std::vector<Edge>& edges, cv::Size canvas, const PixelWindow& w, std::uint8_t value,
                std::uint8_t* out) {
  if (edges.size() < 2) return;
  std::int64_t y_min = INT_MAX, y_max = INT_MIN;
  std::int64_t x_min = INT64_MAX, x_max = -1;  // OpenCV: 0x7FF..F and 0xFF..F (= -1)
  for (const Edge& e : edges) {
    const std::int64_t x1 = e.x + (e.y1 - e.y0) * e.dx;
    y_min = std::min(y_min, e.y0);
    y_max = std::max(y_max, e.y1);
    x_min = std::min({x_min, e.x, x1});
    x_max = std::max({x_max, e.x, x1});
  }
  if (y_max < 0 || y_min >= canvas.height || x_max < 0 || x_min >= (std::int64_t{canvas.width} << kShift)) return;
  y_max = std::min<std::int64_t>(y_max, canvas.height);

  // Rows OpenCV draws (y >= 0: rows above the canvas only advance the edges) in the window.
  const std::int64_t y_lo = std::max({y_min, std::int64_t{0}, w.row0});
  const std::int64_t y_hi = std::min(y_max, w.row0 + w.rows);
  if (y_lo >= y_hi) return;
  std::vector<const Edge*> near;
  for (const Edge& e : edges) {
    if (e.y0 < y_hi && e.y1 > y_lo) near.push_back(&e);
  }
  std::vector<std::int64_t> xs;
  const std::int64_t c_lo = std::max<std::int64_t>(w.col0, 0);
  const std::int64_t c_hi = std::min<std::int64_t>(w.col0 + w.cols, canvas.width) - 1;
  for (std::int64_t y = y_lo; y < y_hi; ++y) {
    xs.clear();
    for (const Edge* e : near) {
      if (e->y0 <= y && y < e->y1) xs.push_back(e->x + (y - e->y0) * e->dx);
    }
    std::sort(xs.begin(), xs.end());
    std::uint8_t* row = out + (y - w.row0) * w.cols;
    for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
      // x1 = ceil(left), x2 = floor(right), as OpenCV converts them.
      const std::int64_t x1 = std::max((xs[k] + kOne - 1) >> kShift, c_lo);
      const std::int64_t x2 = std::min(xs[k + 1] >> kShift, c_hi);
      if (x1 <= x2) std::memset(row + (x1 - w.col0), value, static_cast<std::size_t>(x2 - x1 + 1));
    }
  }
}

}  // namespace

void fill_poly_window(std::span<const std::vector<LatticePoint>> contours, std::int32_t canvas_rows,
                      std::int32_t canvas_cols, const PixelWindow& window, std::uint8_t value,
                      std::uint8_t* out) {
  if (canvas_rows <= 0 || canvas_cols <= 0 || window.rows <= 0 || window.cols <= 0) return;
  const cv::Size canvas(canvas_cols, canvas_rows);
  std::vector<Edge> edges;
  for (const auto& contour : contours) collect_edges(contour, canvas, window, value, out, edges);
  fill_edges(edges, canvas, window, value, out);
}

}  // namespace covernet::eval
