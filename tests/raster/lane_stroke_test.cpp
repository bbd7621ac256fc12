// The capsule stroke of the fast path's lanes: hand-computed spans, the image edges, and
// how near its pixels are to cv::polylines at the fast path's settings (5 px, 4 sub-pixel
// bits) on 1 m-step centerlines like the map's.

#include "covernet/raster/detail/lane_stroke.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace {

using covernet::geometry::Vec2;
using covernet::raster::detail::kCvLine5pxRadiusPx;
using covernet::raster::detail::kLaneMergeTolerancePx;
using covernet::raster::detail::merge_collinear;
using covernet::raster::detail::stroke_polyline;
using covernet::raster::detail::stroke_segment;

// The columns set on a row, as [first, last]; {-1, -1} when none.
std::pair<int, int> span_of(const cv::Mat& m, int row) {
  int first = -1, last = -1;
  for (int c = 0; c < m.cols; ++c) {
    if (m.at<std::uint8_t>(row, c) != 0) {
      if (first < 0) first = c;
      last = c;
    }
  }
  return {first, last};
}

// Segment (10, 10)-(20, 10), radius 2.5. Row 10: the slab's x in [10, 20] and the discs'
// [7.5, 12.5], [17.5, 22.5]: columns 8..22. Row 8 (2 below the axis): the slab still
// (2 <= 2.5), discs of half-chord sqrt(6.25 - 4) = 1.5: [8.5, 21.5], columns 9..21. Row
// 12.5 would be the rim; rows 7 and 13 are 3 away: empty. Every other pixel stays 0.
TEST(LaneStroke, HorizontalSegmentByHand) {
  cv::Mat m(30, 30, CV_8U, cv::Scalar(0));
  stroke_segment(m, {10, 10}, {20, 10}, 2.5, 7);
  EXPECT_EQ(span_of(m, 7), std::make_pair(-1, -1));
  EXPECT_EQ(span_of(m, 8), std::make_pair(9, 21));
  EXPECT_EQ(span_of(m, 9), std::make_pair(8, 22));  // half-chord sqrt(5.25) = 2.29: [7.71, 22.29]
  EXPECT_EQ(span_of(m, 10), std::make_pair(8, 22));
  EXPECT_EQ(span_of(m, 11), std::make_pair(8, 22));
  EXPECT_EQ(span_of(m, 12), std::make_pair(9, 21));
  EXPECT_EQ(span_of(m, 13), std::make_pair(-1, -1));
  EXPECT_EQ(cv::countNonZero(m), 13 + 15 * 3 + 13);
  EXPECT_EQ(m.at<std::uint8_t>(10, 15), 7);
}

// A 45-degree segment (0, 0)-(10, 10), radius 2: a pixel is in iff its distance to the
// segment is <= 2. Checked against that definition on every pixel (the distance computed
// here independently, by projection clamped to the segment).
TEST(LaneStroke, DiagonalSegmentEqualsTheDistanceDefinition) {
  cv::Mat m(20, 20, CV_8U, cv::Scalar(0));
  const Vec2 a{3.3, 2.1}, b{13.7, 12.9};
  stroke_segment(m, a, b, 2.0, 1);
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      const double dx = b.x - a.x, dy = b.y - a.y;
      const double t = std::clamp(((c - a.x) * dx + (r - a.y) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
      const double d = std::hypot(c - (a.x + t * dx), r - (a.y + t * dy));
      if (std::abs(d - 2.0) < 1e-6) continue;  // on the rim: either is right
      EXPECT_EQ(m.at<std::uint8_t>(r, c) != 0, d < 2.0) << "row " << r << " col " << c << " distance " << d;
    }
  }
}

// A point segment is a disc: radius 1.5 about (5, 5) is the 3x3 block and the 4 pixels at
// distance 1 beyond... i.e. the pixels with dx^2 + dy^2 <= 2.25: 9 (|dx|, |dy| <= 1) + 0.
TEST(LaneStroke, PointIsADisc) {
  cv::Mat m(11, 11, CV_8U, cv::Scalar(0));
  stroke_segment(m, {5, 5}, {5, 5}, 1.5, 3);
  EXPECT_EQ(cv::countNonZero(m), 9);
  cv::Mat n(11, 11, CV_8U, cv::Scalar(0));
  stroke_segment(n, {5, 5}, {5, 5}, 2.0, 3);  // adds (5 +- 2, 5), (5, 5 +- 2)
  EXPECT_EQ(cv::countNonZero(n), 13);
}

// Segments partly or wholly outside the image touch only its pixels (no write past it:
// the image is a view into a larger guard buffer that must stay 0).
TEST(LaneStroke, ClipsToTheImage) {
  cv::Mat guard(40, 40, CV_8U, cv::Scalar(0));
  cv::Mat view = guard(cv::Rect(10, 10, 20, 20));
  stroke_segment(view, {-30, 5}, {50, 5}, 2.5, 9);   // crosses the whole view
  stroke_segment(view, {5, -100}, {5, -50}, 2.5, 9); // wholly above
  stroke_segment(view, {-5, -5}, {2, 2}, 2.5, 9);    // enters at a corner
  EXPECT_EQ(span_of(view, 5), std::make_pair(0, 19));
  EXPECT_EQ(cv::countNonZero(guard) - cv::countNonZero(view), 0);
  EXPECT_EQ(view.at<std::uint8_t>(0, 0), 9);
  EXPECT_EQ(view.at<std::uint8_t>(19, 19), 0);
}

// A polyline skips the disc about each inner joint (the segment before drew it): the
// same pixels as a stroke_segment per segment.
TEST(LaneStroke, PolylineEqualsItsSegments) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-20.0, 120.0);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<Vec2> pts;
    for (int i = 0; i < 8; ++i) pts.push_back({coord(rng), coord(rng)});
    if (trial % 10 == 0) pts[3] = pts[2];  // a zero-length segment
    if (trial % 10 == 1) pts[4].y = pts[3].y, pts[5].x = pts[4].x;  // horizontal, vertical
    cv::Mat whole(100, 100, CV_8U, cv::Scalar(0)), parts(100, 100, CV_8U, cv::Scalar(0));
    stroke_polyline(whole, pts, 3.5, 1);
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) stroke_segment(parts, pts[i], pts[i + 1], 3.5, 1);
    ASSERT_EQ(cv::countNonZero(whole != parts), 0) << "trial " << trial;
  }
}

// Against cv::polylines (5 px, LINE_8, 4 sub-pixel bits: what the fast path drew before)
// on random 1 m-step (10 px) centerlines, many leaving the image: the same thick line up
// to its rim. Of the pixels either draws, the share both draw (intersection over union;
// 0.975 measured at kCvLine5pxRadiusPx), and the share of OpenCV's the stroke misses
// (0.9%). A radius 0.1 px off drops the union share below 0.97 (the header's figures).
TEST(LaneStroke, CloseToOpenCvThickPolylines) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> start(-40.0, 540.0), turn(-0.3, 0.3), heading(0.0, 6.3);
  std::uniform_int_distribution<int> length(2, 60);
  std::size_t both = 0, either = 0, missed = 0, cv_pixels = 0;
  for (int trial = 0; trial < 40; ++trial) {
    cv::Mat ours(500, 500, CV_8U, cv::Scalar(0)), theirs(500, 500, CV_8U, cv::Scalar(0));
    for (int lane = 0; lane < 20; ++lane) {
      double x = start(rng), y = start(rng), yaw = heading(rng);
      std::vector<Vec2> pts{{x, y}};
      std::vector<cv::Point> fixed{{static_cast<int>(std::lround(x * 16)), static_cast<int>(std::lround(y * 16))}};
      for (int i = 0, n = length(rng); i < n; ++i) {
        yaw += turn(rng);
        x += 10 * std::cos(yaw), y += 10 * std::sin(yaw);
        pts.push_back({x, y});
        fixed.emplace_back(static_cast<int>(std::lround(x * 16)), static_cast<int>(std::lround(y * 16)));
      }
      stroke_polyline(ours, pts, kCvLine5pxRadiusPx, 1);
      const cv::Point* p = fixed.data();
      const int n = static_cast<int>(fixed.size());
      cv::polylines(theirs, &p, &n, 1, false, cv::Scalar(1), 5, cv::LINE_8, 4);
    }
    both += cv::countNonZero(ours & theirs);
    either += cv::countNonZero(ours | theirs);
    missed += cv::countNonZero(theirs & ~ours);
    cv_pixels += cv::countNonZero(theirs);
  }
  const double iou = double(both) / either, miss = double(missed) / cv_pixels;
  std::printf("stroke vs cv::polylines: IoU %.4f, OpenCV pixels missed %.4f\n", iou, miss);
  EXPECT_GE(iou, 0.97);
  EXPECT_LE(miss, 0.015);
}

// ---- merge_collinear ----

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
  const double t = len2 > 0.0 ? std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(p.x - (a.x + t * dx), p.y - (a.y + t * dy));
}

double distance_to_polyline(const Vec2& p, const std::vector<Vec2>& pts) {
  double d = std::hypot(p.x - pts[0].x, p.y - pts[0].y);
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) d = std::min(d, distance_to_segment(p, pts[i], pts[i + 1]));
  return d;
}

bool same(const Vec2& a, const Vec2& b) { return a.x == b.x && a.y == b.y; }

// The indices in `in` of the points of `out` (a subsequence of copies, first and last kept).
std::vector<std::size_t> kept_indices(const std::vector<Vec2>& in, const std::vector<Vec2>& out) {
  std::vector<std::size_t> idx;
  std::size_t j = 0;
  for (std::size_t i = 0; i < in.size() && j < out.size(); ++i) {
    if (same(in[i], out[j])) idx.push_back(i), ++j;
  }
  EXPECT_EQ(idx.size(), out.size()) << "out is not a subsequence of in";
  return idx;
}

// A straight lane at 1 m (10 px) steps, at an angle that makes every coordinate inexact:
// one chord, its two ends.
TEST(MergeCollinear, AStraightLaneIsOneChord) {
  std::vector<Vec2> pts, out;
  for (int i = 0; i <= 50; ++i) pts.push_back({3.1 + 10 * i * std::cos(0.7), 401.3 - 10 * i * std::sin(0.7)});
  merge_collinear(pts, kLaneMergeTolerancePx, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(same(out[0], pts.front()));
  EXPECT_TRUE(same(out[1], pts.back()));
}

// Corners and a lane that turns back keep their turning points; nothing is merged across.
TEST(MergeCollinear, KeepsCornersAndTurningBack) {
  std::vector<Vec2> out;
  merge_collinear(std::vector<Vec2>{{0, 0}, {10, 0}, {20, 0}, {20, 10}, {20, 20}}, 0.05, out);
  EXPECT_EQ(out, (std::vector<Vec2>{{0, 0}, {20, 0}, {20, 20}}));
  // Straight back along itself: every point is on the line, but the chord would not pass
  // through (20, 0).
  merge_collinear(std::vector<Vec2>{{0, 0}, {10, 0}, {20, 0}, {10, 0}, {0, 0}}, 0.05, out);
  EXPECT_EQ(out, (std::vector<Vec2>{{0, 0}, {20, 0}, {0, 0}}));
  merge_collinear(std::vector<Vec2>{}, 0.05, out);
  EXPECT_TRUE(out.empty());
  merge_collinear(std::vector<Vec2>{{1, 2}}, 0.05, out);
  EXPECT_EQ(out, (std::vector<Vec2>{{1, 2}}));
  merge_collinear(std::vector<Vec2>{{1, 2}, {1, 2}, {5, 2}}, 0.05, out);  // a repeated point
  EXPECT_TRUE(same(out.front(), {1, 2}) && same(out.back(), {5, 2}));
}

// An arc of radius R = 10,000 px at 10 px steps (angle step 0.001 rad). A chord over k
// steps passes its farthest inner point at R (1 - cos(k 0.001 / 2)) for even k and
// R (cos(0.0005) - cos(k 0.0005)) for odd k: 0.045 px at k = 6, 0.060 at k = 7. At a
// 0.05 px tolerance each chord is 6 steps: 60 steps -> 10 chords, every 6th point kept.
TEST(MergeCollinear, AGentleArcByHand) {
  std::vector<Vec2> pts, out;
  const double R = 10000.0;
  for (int i = 0; i <= 60; ++i) pts.push_back({250 + R * std::sin(i * 0.001), 250 + R - R * std::cos(i * 0.001)});
  merge_collinear(pts, 0.05, out);
  const auto idx = kept_indices(pts, out);
  ASSERT_EQ(idx.size(), 11u);
  for (std::size_t k = 0; k < idx.size(); ++k) EXPECT_EQ(idx[k], 6 * k);
}

// The contract on random centerlines, straight, gently and sharply curved: every dropped
// point lies within the tolerance of the chord that replaced it; and the capsules of
// the merged and the original polylines differ only at pixels whose distance to the
// original is within the tolerance of the radius (their rim).
TEST(MergeCollinear, ChordsStayWithinTheToleranceAndChangeOnlyTheRim) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> start(40.0, 160.0), heading(0.0, 6.3);
  const double turns[] = {0.0, 1e-4, 3e-3, 0.05, 0.3};
  std::size_t dropped = 0, changed = 0, drawn = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double turn = turns[trial % 5], tol = trial % 2 == 0 ? kLaneMergeTolerancePx : 0.2;
    double x = start(rng), y = start(rng), yaw = heading(rng);
    std::vector<Vec2> pts{{x, y}}, out;
    for (int i = 0; i < 30; ++i) {
      yaw += std::uniform_real_distribution<double>(-turn, turn)(rng);
      x += 10 * std::cos(yaw), y += 10 * std::sin(yaw);
      pts.push_back({x, y});
    }
    merge_collinear(pts, tol, out);
    const auto idx = kept_indices(pts, out);
    ASSERT_EQ(idx.front(), 0u);
    ASSERT_EQ(idx.back(), pts.size() - 1);
    for (std::size_t k = 0; k + 1 < idx.size(); ++k) {
      for (std::size_t i = idx[k] + 1; i < idx[k + 1]; ++i) {
        EXPECT_LE(distance_to_segment(pts[i], out[k], out[k + 1]), tol + 1e-9) << "trial " << trial << " point " << i;
      }
    }
    dropped += pts.size() - out.size();
    cv::Mat whole(500, 500, CV_8U, cv::Scalar(0)), merged(500, 500, CV_8U, cv::Scalar(0));
    stroke_polyline(whole, pts, kCvLine5pxRadiusPx, 1);
    stroke_polyline(merged, out, kCvLine5pxRadiusPx, 1);
    for (int r = 0; r < whole.rows; ++r) {
      for (int c = 0; c < whole.cols; ++c) {
        if (whole.at<std::uint8_t>(r, c) == merged.at<std::uint8_t>(r, c)) continue;
        ++changed;
        const double d = distance_to_polyline({double(c), double(r)}, pts);
        EXPECT_NEAR(d, kCvLine5pxRadiusPx, tol + 1e-9) << "trial " << trial << " pixel (" << r << ", " << c << ")";
      }
    }
    drawn += cv::countNonZero(whole);
  }
  std::printf("merge_collinear: %zu points dropped; %zu of %zu stroked pixels changed\n", dropped, changed, drawn);
  EXPECT_GT(dropped, 200u);  // the straight and gently curved lanes did merge
}

}  // namespace
