#include "covernet/eval/fill_poly_window.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace covernet::eval {
namespace {

using Contours = std::vector<std::vector<LatticePoint>>;

// The reference: cv::fillPoly on the whole canvas, as the devkit calls it (LINE_8).
cv::Mat opencv_fill(const cv::Mat& background, const Contours& contours, std::uint8_t value) {
  cv::Mat canvas = background.clone();
  std::vector<std::vector<cv::Point>> pts;
  for (const auto& c : contours) {
    pts.emplace_back();
    for (const auto& p : c) pts.back().emplace_back(p.x, p.y);
  }
  cv::fillPoly(canvas, pts, cv::Scalar(value));
  return canvas;
}

// Our window of the same call, started from the same background.
std::vector<std::uint8_t> window_fill(const cv::Mat& background, const Contours& contours, std::uint8_t value,
                                      const PixelWindow& w) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w.rows * w.cols), 77);
  for (std::int64_t r = 0; r < w.rows; ++r)
    for (std::int64_t c = 0; c < w.cols; ++c) {
      const std::int64_t gr = w.row0 + r, gc = w.col0 + c;
      if (gr >= 0 && gc >= 0 && gr < background.rows && gc < background.cols)
        out[static_cast<std::size_t>(r * w.cols + c)] = background.at<std::uint8_t>(int(gr), int(gc));
    }
  fill_poly_window(contours, background.rows, background.cols, w, value, out.data());
  return out;
}

// Pixels of the window that differ from OpenCV's canvas; outside the canvas the window
// must keep its filler (77): nothing is drawn there.
int differences(const cv::Mat& expected, const std::vector<std::uint8_t>& got, const PixelWindow& w) {
  int n = 0;
  for (std::int64_t r = 0; r < w.rows; ++r)
    for (std::int64_t c = 0; c < w.cols; ++c) {
      const std::int64_t gr = w.row0 + r, gc = w.col0 + c;
      const bool inside = gr >= 0 && gc >= 0 && gr < expected.rows && gc < expected.cols;
      const std::uint8_t want = inside ? expected.at<std::uint8_t>(int(gr), int(gc)) : 77;
      n += got[static_cast<std::size_t>(r * w.cols + c)] != want;
    }
  return n;
}

TEST(FillPolyWindow, SquareFillsItsLatticePointsEdgesIncluded) {
  // Corners (2, 3) and (5, 6): columns 2..5, rows 3..6, 16 pixels, by hand.
  const Contours square = {{{2, 3}, {5, 3}, {5, 6}, {2, 6}}};
  std::vector<std::uint8_t> out(10 * 10, 0);
  fill_poly_window(square, 10, 10, {0, 0, 10, 10}, 1, out.data());
  int on = 0;
  for (int r = 0; r < 10; ++r)
    for (int c = 0; c < 10; ++c) {
      const bool want = c >= 2 && c <= 5 && r >= 3 && r <= 6;
      EXPECT_EQ(out[r * 10 + c], want ? 1 : 0) << "row " << r << " col " << c;
      on += out[r * 10 + c];
    }
  EXPECT_EQ(on, 16);
  // A window keeps only its part, in its own coordinates.
  std::vector<std::uint8_t> part(3 * 2, 0);
  fill_poly_window(square, 10, 10, {5, 4, 3, 2}, 1, part.data());  // rows 5..7, cols 4..5
  EXPECT_EQ(part, (std::vector<std::uint8_t>{1, 1, 1, 1, 0, 0}));
}

TEST(FillPolyWindow, EqualsOpenCvOnRandomPolygonsInEveryWindow) {
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> bit(0, 1);
  int checked_windows = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 40 + trial % 37, cols = 50 + (trial * 7) % 41;
    cv::Mat background(rows, cols, CV_8U);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) background.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(bit(rng));
    // 1-3 contours; vertices mostly near the canvas, some far outside (clipLine's cases),
    // star-shaped or wild (self-crossing: even-odd).
    Contours contours(1 + trial % 3);
    for (auto& contour : contours) {
      const int n = 3 + static_cast<int>(rng() % 14);
      const double cx = std::uniform_real_distribution<double>(-20, cols + 20)(rng);
      const double cy = std::uniform_real_distribution<double>(-20, rows + 20)(rng);
      const double radius = std::uniform_real_distribution<double>(3, 2.0 * (rows + cols))(rng);
      const bool wild = trial % 5 == 0;
      for (int i = 0; i < n; ++i) {
        const double a = wild ? std::uniform_real_distribution<double>(0, 6.283)(rng) : 6.283 * i / n;
        const double rr = radius * std::uniform_real_distribution<double>(0.2, 1.0)(rng);
        contour.push_back({static_cast<std::int32_t>(std::lround(cx + rr * std::cos(a))),
                           static_cast<std::int32_t>(std::lround(cy + rr * std::sin(a)))});
      }
      if (trial % 4 == 1) contour.push_back(contour.front());  // closed, as shapely gives rings
      if (trial % 7 == 3) contour.push_back(contour.back());   // a repeated vertex
    }
    const std::uint8_t value = trial % 2 == 0 ? 1 : 0;
    const cv::Mat expected = opencv_fill(background, contours, value);
    // The whole canvas, a grid of small tiles covering it, and windows hanging over it.
    std::vector<PixelWindow> windows = {{0, 0, rows, cols}, {-5, -7, rows + 12, cols + 9}};
    const int tile = 5 + trial % 11;
    for (int r0 = 0; r0 < rows; r0 += tile)
      for (int c0 = 0; c0 < cols; c0 += tile) windows.push_back({r0, c0, tile, tile});
    for (const PixelWindow& w : windows) {
      const auto got = window_fill(background, contours, value, w);
      ASSERT_EQ(differences(expected, got, w), 0)
          << "trial " << trial << " window " << w.row0 << "," << w.col0 << " " << w.rows << "x" << w.cols;
      ++checked_windows;
    }
  }
  EXPECT_GT(checked_windows, 10000);
}

TEST(FillPolyWindow, EmptyInputsChangeNothing) {
  std::vector<std::uint8_t> out(4, 9);
  fill_poly_window(Contours{}, 2, 2, {0, 0, 2, 2}, 1, out.data());
  fill_poly_window(Contours{{{0, 0}, {1, 1}, {0, 1}}}, 0, 2, {0, 0, 2, 2}, 1, out.data());  // no canvas
  EXPECT_EQ(out, (std::vector<std::uint8_t>(4, 9)));
}

}  // namespace
}  // namespace covernet::eval
