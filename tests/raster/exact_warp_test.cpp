// The exact sparse warp against OpenCV's own cv::warpAffine on float64 images, bit for
// bit, and the ring clipper.

#include "covernet/raster/detail/exact_warp.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <random>

#include "covernet/raster/detail/polygon_clip.hpp"

namespace {

using covernet::raster::detail::IndexedCanvas;

TEST(RasterExactWarp, EqualsCvWarpAffineThenCropThenTruncate) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> colour(0.0, 255.0), angle(-180.0, 180.0);
  std::uniform_int_distribution<int> pos(-40, 240);
  IndexedCanvas canvas;
  for (int trial = 0; trial < 12; ++trial) {
    const int side = 200;
    canvas.reset(side);
    // Lines and boxes of unrounded colours, some crossing the border.
    for (int k = 0; k < 40; ++k) {
      const auto id = canvas.add_color({colour(rng), colour(rng), colour(rng)});
      if (k % 2) {
        const cv::Point a(pos(rng), pos(rng)), b(pos(rng), pos(rng));
        cv::line(canvas.ids(), a, b, cv::Scalar(id), 5);
        const cv::Rect bounds(cv::Point(std::min(a.x, b.x), std::min(a.y, b.y)),
                              cv::Point(std::max(a.x, b.x) + 1, std::max(a.y, b.y) + 1));
        canvas.mark({bounds.x - 5, bounds.y - 5, bounds.width + 10, bounds.height + 10});
      } else {
        const cv::Point c(pos(rng), pos(rng));
        std::vector<std::vector<cv::Point>> box{{c, c + cv::Point(9, 2), c + cv::Point(7, 13), c + cv::Point(-2, 11)}};
        cv::fillPoly(canvas.ids(), box, cv::Scalar(id));
        canvas.mark(cv::boundingRect(box[0]));
      }
    }
    // An angle that is a multiple of 90 degrees hits the exact-zero cases too.
    const double degrees = trial == 0 ? 90.0 : trial == 1 ? -180.0 : angle(rng);
    const cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(100.0f, 100.0f), degrees, 1);
    const cv::Mat f64 = canvas.to_float64();
    cv::Mat warped;
    cv::warpAffine(f64, warped, m, cv::Size(side, side));
    const int x0 = 37, x1 = 163, rows = 125;
    cv::Mat expected(rows, x1 - x0, CV_8UC3);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < x1 - x0; ++c) {
        for (int k = 0; k < 3; ++k) {
          expected.ptr<std::uint8_t>(r)[3 * c + k] = static_cast<std::uint8_t>(warped.ptr<double>(r)[3 * (c + x0) + k]);
        }
      }
    }
    cv::Mat got;
    covernet::raster::detail::warp_crop_u8(canvas, m, x0, x1, rows, got);
    ASSERT_EQ(got.size(), expected.size());
    EXPECT_EQ(cv::countNonZero(got.reshape(1) != expected.reshape(1)), 0) << "trial " << trial << " angle " << degrees;
    EXPECT_GT(cv::countNonZero(got.reshape(1)), 0);
    // Whatever is drawn outside the source rectangle is never read.
    const cv::Rect source = covernet::raster::detail::warp_source_rect(m, x0, x1, rows, side);
    cv::Mat outside = canvas.ids().clone();
    outside(source).setTo(0);
    IndexedCanvas only_outside;
    only_outside.reset(side);
    for (std::size_t i = 1; i < canvas.colors().size(); ++i) only_outside.add_color(canvas.colors()[i]);
    outside.copyTo(only_outside.ids());
    only_outside.mark({0, 0, side, side});
    cv::Mat none;
    covernet::raster::detail::warp_crop_u8(only_outside, m, x0, x1, rows, none);
    EXPECT_EQ(cv::countNonZero(none.reshape(1)), 0);
  }
}

TEST(RasterPolygonClip, SquareAgainstBox) {
  using covernet::geometry::Vec2;
  std::vector<Vec2> out;
  // Wholly inside: unchanged.
  covernet::raster::detail::clip_ring_to_box({{1, 1}, {2, 1}, {2, 2}}, 0, 0, 10, 10, out);
  EXPECT_EQ(out, (std::vector<Vec2>{{1, 1}, {2, 1}, {2, 2}}));
  // A square straddling x = 10: cut at the edge.
  covernet::raster::detail::clip_ring_to_box({{8, 2}, {12, 2}, {12, 6}, {8, 6}}, 0, 0, 10, 10, out);
  EXPECT_EQ(out, (std::vector<Vec2>{{8, 2}, {10, 2}, {10, 6}, {8, 6}}));
  // Wholly outside: empty.
  covernet::raster::detail::clip_ring_to_box({{20, 20}, {30, 20}, {30, 30}}, 0, 0, 10, 10, out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
