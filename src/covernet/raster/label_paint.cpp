#include "covernet/raster/detail/label_paint.hpp"

#include <cstring>
#include <stdexcept>

namespace covernet::raster::detail {

LabelPainter::LabelPainter(const Palette& palette) : palette_(palette) {
  for (int i = 0; i < 256; ++i) {
    std::uint8_t four[4] = {palette[i][0], palette[i][1], palette[i][2], 0};
    std::memcpy(&packed_[i], four, 4);
    for (int k = 0; k < kBlock; ++k) std::memcpy(&block_[i][3 * k], palette[i].data(), 3);
  }
}

void LabelPainter::paint(const cv::Mat& labels, cv::Mat& out) const {
  if (labels.type() != CV_8UC1 || out.type() != CV_8UC3 || labels.size() != out.size()) {
    throw std::invalid_argument("LabelPainter::paint: needs CV_8UC1 labels and a CV_8UC3 image of their size");
  }
  const int cols = labels.cols;
  if (cols == 0) return;
  for (int r = 0; r < labels.rows; ++r) {
    const std::uint8_t* l = labels.ptr<std::uint8_t>(r);
    std::uint8_t* o = out.ptr<std::uint8_t>(r);
    int c = 0;
    // Blocks while one pixel at least is left after them: the row's last pixel is stored
    // as 3 bytes below, so the 4-byte stores of a mixed block stay inside the row.
    for (; c + kBlock < cols; c += kBlock) {
      std::uint64_t lo, hi;
      std::memcpy(&lo, l + c, 8);
      std::memcpy(&hi, l + c + 8, 8);
      const std::uint64_t same = 0x0101010101010101ull * l[c];
      if (lo == same && hi == same) {
        std::memcpy(o + 3 * c, block_[l[c]].data(), 3 * kBlock);
      } else {
        for (int k = c; k < c + kBlock; ++k) std::memcpy(o + 3 * k, &packed_[l[k]], 4);
      }
    }
    for (; c + 1 < cols; ++c) std::memcpy(o + 3 * c, &packed_[l[c]], 4);
    std::memcpy(o + 3 * (cols - 1), palette_[l[cols - 1]].data(), 3);
  }
}

}  // namespace covernet::raster::detail
