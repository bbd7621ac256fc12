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

// memset(p, label, n) for n >= 1, inline: most spans are ~7 bytes, where the call and its
// size dispatch cost as much as the stores. Two overlapping stores cover 1..16 bytes.
inline void fill_span(std::uint8_t* p, std::size_t n, std::uint8_t label) {
  const std::uint64_t eight = 0x0101010101010101ull * label;
  if (n >= 8 && n <= 16) {
    std::memcpy(p, &eight, 8);
    std::memcpy(p + n - 8, &eight, 8);
  } else if (n >= 4 && n < 8) {
    const auto four = static_cast<std::uint32_t>(eight);
    std::memcpy(p, &four, 4);
    std::memcpy(p + n - 4, &four, 4);
  } else if (n < 4) {
    p[0] = label, p[n / 2] = label, p[n - 1] = label;
  } else {
    std::memset(p, label, n);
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
    fill_span(labels.ptr<std::uint8_t>(row) + static_cast<int>(c0), static_cast<std::size_t>(c1 - c0) + 1, label);
  }
}

double cross(const geometry::Vec2& a, const geometry::Vec2& b) { return a.x * b.y - a.y * b.x; }

// The directions d from a chord's start with cross(lo, d) >= 0 and cross(d, hi) >= 0:
// those whose line passes within the tolerance of each point added (each point's own
// wedge is its direction turned by +-asin(tolerance / distance); all are < 90 degrees
// wide, so two cross products decide membership).
struct Wedge {
  bool bounded = false;  // no point beyond the tolerance yet: every direction passes
  bool empty = false;
  geometry::Vec2 lo{}, hi{};

  bool admits(const geometry::Vec2& d) const {
    return !empty && (!bounded || (cross(lo, d) >= 0.0 && cross(d, hi) >= 0.0 && d.x * lo.x + d.y * lo.y > 0.0));
  }
  // Narrows to the directions that also pass within `tolerance` of the point at offset d
  // (length `length`) from the start.
  void narrow(const geometry::Vec2& d, double length, double tolerance) {
    if (length <= tolerance) return;  // the start itself is within tolerance of it
    const double s = tolerance / length, c = std::sqrt(1.0 - s * s);
    const geometry::Vec2 u{d.x / length, d.y / length};
    const geometry::Vec2 point_lo{u.x * c + u.y * s, -u.x * s + u.y * c}, point_hi{u.x * c - u.y * s, u.x * s + u.y * c};
    if (!bounded) {
      lo = point_lo, hi = point_hi, bounded = true;
      return;
    }
    if (cross(lo, point_lo) > 0.0) lo = point_lo;  // the tighter (more counter-clockwise) bound
    if (cross(point_hi, hi) > 0.0) hi = point_hi;  // the tighter (more clockwise) bound
    empty |= cross(lo, hi) < 0.0 || lo.x * hi.x + lo.y * hi.y <= 0.0;
  }
};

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

void merge_collinear(std::span<const geometry::Vec2> points, double tolerance_px, std::vector<geometry::Vec2>& out) {
  out.clear();
  if (points.empty()) return;
  out.push_back(points[0]);
  std::size_t start = 0;
  Wedge wedge;
  double reach = 0.0;  // the farthest point from the start so far
  for (std::size_t k = 1; k < points.size(); ++k) {
    geometry::Vec2 d{points[k].x - points[start].x, points[k].y - points[start].y};
    double length = std::sqrt(d.x * d.x + d.y * d.y);
    if (k > start + 1 && !(length >= reach && wedge.admits(d))) {
      start = k - 1;  // the chord ends at the point before: it starts the next one
      out.push_back(points[start]);
      wedge = Wedge{}, reach = 0.0;
      d = {points[k].x - points[start].x, points[k].y - points[start].y};
      length = std::sqrt(d.x * d.x + d.y * d.y);
    }
    wedge.narrow(d, length, tolerance_px);
    reach = std::max(reach, length);
  }
  if (points.size() > 1) out.push_back(points.back());
}

}  // namespace covernet::raster::detail
