#pragma once
// The fast path's last map step: its 8-bit label image (one label per pixel, drawn with
// single-channel fills) turned into RGB through a 256-colour palette. Most of a map
// raster is long runs of one label (areas and their insides), so a block of 16 equal
// labels is one 48-byte copy of that colour repeated; only the blocks an edge or a lane
// crosses go pixel by pixel. On mini_train this cut the paint from ~28% of a fast render
// to a few per cent (docs/raster.md); the pixels are the palette's, as before.

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>

namespace covernet::raster::detail {

using Palette = std::array<std::array<std::uint8_t, 3>, 256>;

class LabelPainter {
 public:
  explicit LabelPainter(const Palette& palette);
  // out(r, c) = palette[labels(r, c)]: labels CV_8UC1, out CV_8UC3 of the same size (either
  // may be a view with its own row stride). No store reaches past a row of `out`.
  void paint(const cv::Mat& labels, cv::Mat& out) const;

 private:
  static constexpr int kBlock = 16;  // pixels per equal-label test: two 8-byte compares
  Palette palette_;
  std::array<std::uint32_t, 256> packed_;  // a colour as 4 bytes, the 4th 0 (overwritten by the next pixel)
  std::array<std::array<std::uint8_t, 3 * kBlock>, 256> block_;  // a colour 16 times
};

}  // namespace covernet::raster::detail
