// The label painter against the plain per-pixel palette lookup, on label images of runs
// and noise at widths around its 16-pixel blocks, in views with guard bytes around rows.

#include "covernet/raster/detail/label_paint.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

namespace {

using covernet::raster::detail::LabelPainter;
using covernet::raster::detail::Palette;

Palette random_palette(std::mt19937& rng) {
  Palette p{};
  std::uniform_int_distribution<int> byte(0, 255);
  for (auto& c : p) c = {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                         static_cast<std::uint8_t>(byte(rng))};
  return p;
}

// Runs of random length and label, with single-pixel noise now and then.
cv::Mat random_labels(std::mt19937& rng, int rows, int cols) {
  cv::Mat labels(rows, cols, CV_8UC1);
  std::uniform_int_distribution<int> label(0, 255), run(1, 60), coin(0, 9);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols;) {
      const int n = std::min(run(rng), cols - c);
      const auto v = static_cast<std::uint8_t>(label(rng));
      for (int k = 0; k < n; ++k) labels.at<std::uint8_t>(r, c + k) = coin(rng) == 0 ? label(rng) : v;
      c += n;
    }
  }
  return labels;
}

TEST(RasterLabelPaint, EqualsThePaletteLookupPixelForPixelAndStaysInItsRows) {
  std::mt19937 rng(11);
  const Palette palette = random_palette(rng);
  const LabelPainter painter(palette);
  for (int cols : {1, 2, 15, 16, 17, 31, 32, 33, 47, 48, 49, 500}) {
    const int rows = 7;
    const cv::Mat labels = random_labels(rng, rows, cols);
    // The image is a view into a wider one: 2 guard pixels each side of every row.
    cv::Mat wide(rows, cols + 4, CV_8UC3, cv::Scalar(77, 77, 77));
    cv::Mat out = wide(cv::Rect(2, 0, cols, rows));
    painter.paint(labels, out);
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const auto& want = palette[labels.at<std::uint8_t>(r, c)];
        const auto& got = out.at<cv::Vec3b>(r, c);
        ASSERT_TRUE(got[0] == want[0] && got[1] == want[1] && got[2] == want[2])
            << cols << " cols, at " << r << ", " << c;
      }
      for (int c : {0, 1, cols + 2, cols + 3}) {
        ASSERT_EQ(wide.at<cv::Vec3b>(r, c), cv::Vec3b(77, 77, 77)) << cols << " cols: guard " << c << " of row " << r;
      }
    }
  }
}

TEST(RasterLabelPaint, RefusesMismatchedImages) {
  const LabelPainter painter(Palette{});
  cv::Mat labels(4, 4, CV_8UC1, cv::Scalar(0)), out(4, 5, CV_8UC3);
  EXPECT_THROW(painter.paint(labels, out), std::invalid_argument);
  cv::Mat gray(4, 4, CV_8UC1);
  EXPECT_THROW(painter.paint(labels, gray), std::invalid_argument);
}

}  // namespace
