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

}  // namespace
