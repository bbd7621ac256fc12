#pragma once
// The devkit's float64 intermediate canvas and its rotation, kept exact but cheap.
//
// The devkit draws lanes and agent boxes into an 800 x 800 float64 RGB image, rotates it
// with cv2.warpAffine (bilinear, constant 0 border) and keeps a 500 x 500 crop as uint8
// (numpy's truncating astype). Here the same OpenCV primitives draw, in the same order,
// the index of each primitive's colour into a 16-bit canvas instead (which pixels a
// primitive covers does not depend on the image's depth, and a later primitive
// overwrites an earlier one either way), so that canvas[i] == colors[index[i]] pixel for
// pixel. warp_crop_u8 then reproduces OpenCV 4.6's warpAffine arithmetic for the crop's
// pixels only — the same fixed-point source coordinates (AB_BITS 10, INTER_BITS 5), the
// same float32 bilinear weight table, the same double sum in the same order — reading
// colours through the index, and writes 0 where all four source pixels are background
// (0 * w summed is exactly 0), without reading them where their 8 x 8 tiles were never
// drawn into (the rotated reads would otherwise miss the cache at every pixel). Tested
// bit for bit against cv::warpAffine on float64.

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace covernet::raster::detail {

class IndexedCanvas {
 public:
  // A side x side canvas of background (index 0, colour black).
  void reset(int side);
  int side() const { return ids_.rows; }
  // Registers a colour (devkit scale 0..255, unrounded) and returns the index to draw.
  // At most 65535 colours per canvas.
  std::uint16_t add_color(const std::array<double, 3>& rgb);
  cv::Mat& ids() { return ids_; }  // CV_16UC1
  const cv::Mat& ids() const { return ids_; }
  const std::vector<std::array<double, 3>>& colors() const { return colors_; }
  // The float64 RGB image the devkit would hold (for tests).
  cv::Mat to_float64() const;

  // Whoever draws records where: every pixel drawn must lie in a marked rectangle
  // (clipped to the canvas). warp_crop_u8 does not read tiles never marked.
  static constexpr int kTileShift = 3;  // 8 x 8 pixel tiles
  void mark(cv::Rect rect);
  bool tile_marked(int tx, int ty) const { return tiles_[static_cast<std::size_t>(ty) * tiles_x_ + tx] != 0; }

 private:
  cv::Mat ids_;
  std::vector<std::array<double, 3>> colors_;
  std::vector<std::uint8_t> tiles_;
  int tiles_x_ = 0;
};

// cv::warpAffine(image, W, forward_m (2x3, CV_64F), Size(x_end, rows)) followed by
// W(:, x_begin:x_end).astype(uint8), into `out` (rows x (x_end - x_begin), CV_8UC3).
void warp_crop_u8(const IndexedCanvas& canvas, const cv::Mat& forward_m, int x_begin, int x_end, int rows,
                  cv::Mat& out);

// The source rectangle (canvas pixels) that warp_crop_u8 may read for this crop: what
// is drawn wholly outside it cannot change the result.
cv::Rect warp_source_rect(const cv::Mat& forward_m, int x_begin, int x_end, int rows, int side);

}  // namespace covernet::raster::detail
