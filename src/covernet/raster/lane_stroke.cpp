#include "covernet/raster/detail/lane_stroke.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace covernet::raster::detail {
namespace {

// Slack on the inclusive tests, so that a centre exactly on the rim (a hand-made case,
// or a chord ending at an integer) is not lost to rounding.
constexpr double kSlack = 1e-9;

// The chord of the disc of radius^2 r2 about p on `row`, hulled into [lo, hi].
inline void hull_disc(const geometry::Vec2& p, double r2, int row, double& lo, double& hi) {
  const double t = row - p.y, s = r2 - t * t;
  if (s >= -kSlack) {
    const double w = std::sqrt(std::max(0.0, s));
    lo = std::min(lo, p.x - w), hi = std::max(hi, p.x + w);
  }
}

// stroke_segment, without the disc about `a` when `skip_start_disc` (a polyline's inner
// joint: the segment before drew that disc already).
void stroke(cv::Mat& labels, geometry::Vec2 a, geometry::Vec2 b, double r, std::uint8_t label, bool skip_start_disc) {
  const double r2 = r * r;
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy, r_len = r * std::sqrt(len2);
  const int row_lo = std::max(0, static_cast<int>(std::ceil(std::min(a.y, b.y) - r - kSlack)));
  const int row_hi = std::min(labels.rows - 1, static_cast<int>(std::floor(std::max(a.y, b.y) + r + kSlack)));
  const double col_max = labels.cols - 1;
  // The slab, on the row at t = row - a.y: along the segment (x - a.x) dx + t dy in
  // [0, len2], across it (x - a.x) dy - t dx in [-r len, r len]. Each is an interval of x
  // with ends linear in t (or, where dx or dy is 0, a condition on t alone).
  const double inv_dx = dx != 0.0 ? 1.0 / dx : 0.0, inv_dy = dy != 0.0 ? 1.0 / dy : 0.0;
  const double along_lo = dx > 0.0 ? 0.0 : len2, along_hi = dx > 0.0 ? len2 : 0.0;
  const double across_lo = dy > 0.0 ? -r_len : r_len, across_hi = -across_lo;
  for (int row = row_lo; row <= row_hi; ++row) {
    // The capsule is convex, so its chord on this row is the hull of the chords of its
    // two end discs and of its slab (each a subset of it).
    double lo = 1e300, hi = -1e300;
    if (!skip_start_disc) hull_disc(a, r2, row, lo, hi);
    hull_disc(b, r2, row, lo, hi);
    if (len2 > 0.0) {
      const double t = row - a.y;
      double s_lo = -1e300, s_hi = 1e300;
      bool empty = false;
      if (dx != 0.0) {
        s_lo = std::max(s_lo, a.x + (along_lo - t * dy) * inv_dx), s_hi = std::min(s_hi, a.x + (along_hi - t * dy) * inv_dx);
      } else {
        empty |= t * dy < -kSlack || t * dy > len2 + kSlack;
      }
      if (dy != 0.0) {
        s_lo = std::max(s_lo, a.x + (across_lo + t * dx) * inv_dy), s_hi = std::min(s_hi, a.x + (across_hi + t * dx) * inv_dy);
      } else {
        empty |= std::abs(t * dx) > r_len + kSlack;
      }
      if (!empty && s_lo <= s_hi) lo = std::min(lo, s_lo), hi = std::max(hi, s_hi);
    }
    if (lo > hi) continue;
    const double c0 = std::max(0.0, std::ceil(lo - kSlack)), c1 = std::min(col_max, std::floor(hi + kSlack));
    if (c0 > c1) continue;
    std::memset(labels.ptr<std::uint8_t>(row) + static_cast<int>(c0), label, static_cast<std::size_t>(c1 - c0) + 1);
  }
}

void check_labels(const cv::Mat& labels) {
  if (labels.type() != CV_8UC1) throw std::invalid_argument("lane stroke: needs CV_8UC1 labels");
}

}  // namespace

void stroke_segment(cv::Mat& labels, geometry::Vec2 a, geometry::Vec2 b, double radius_px, std::uint8_t label) {
  check_labels(labels);
  stroke(labels, a, b, radius_px, label, false);
}

void stroke_polyline(cv::Mat& labels, std::span<const geometry::Vec2> points, double radius_px, std::uint8_t label) {
  check_labels(labels);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) stroke(labels, points[i], points[i + 1], radius_px, label, i > 0);
}

}  // namespace covernet::raster::detail
