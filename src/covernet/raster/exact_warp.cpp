#include "covernet/raster/detail/exact_warp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace covernet::raster::detail {

void IndexedCanvas::reset(int side) {
  ids_.create(side, side, CV_16UC1);
  ids_.setTo(cv::Scalar::all(0));
  colors_.assign(1, {0.0, 0.0, 0.0});
  tiles_x_ = ((side - 1) >> kTileShift) + 1;
  tiles_.assign(static_cast<std::size_t>(tiles_x_) * tiles_x_, 0);
}

void IndexedCanvas::mark(cv::Rect rect) {
  rect &= cv::Rect(0, 0, ids_.cols, ids_.rows);
  if (rect.empty()) return;
  for (int ty = rect.y >> kTileShift; ty <= (rect.y + rect.height - 1) >> kTileShift; ++ty) {
    std::fill_n(tiles_.begin() + static_cast<long>(ty) * tiles_x_ + (rect.x >> kTileShift),
                ((rect.x + rect.width - 1) >> kTileShift) - (rect.x >> kTileShift) + 1, std::uint8_t{1});
  }
}

std::uint16_t IndexedCanvas::add_color(const std::array<double, 3>& rgb) {
  if (colors_.size() > std::numeric_limits<std::uint16_t>::max()) {
    throw std::length_error("IndexedCanvas: more than 65535 primitives on one canvas");
  }
  colors_.push_back(rgb);
  return static_cast<std::uint16_t>(colors_.size() - 1);
}

cv::Mat IndexedCanvas::to_float64() const {
  cv::Mat out(ids_.rows, ids_.cols, CV_64FC3);
  for (int r = 0; r < ids_.rows; ++r) {
    const std::uint16_t* id = ids_.ptr<std::uint16_t>(r);
    double* o = out.ptr<double>(r);
    for (int c = 0; c < ids_.cols; ++c) {
      for (int k = 0; k < 3; ++k) o[3 * c + k] = colors_[id[c]][k];
    }
  }
  return out;
}

namespace {

constexpr int kAbBits = 10, kAbScale = 1 << kAbBits;
constexpr int kInterBits = 5, kInterTab = 1 << kInterBits;
constexpr int kRoundDelta = kAbScale / kInterTab / 2;

// saturate_cast<int>(double): cvRound, round half to even.
int cv_round(double v) { return static_cast<int>(std::lrint(v)); }
int saturate_short(int v) {
  return std::clamp<int>(v, std::numeric_limits<short>::min(), std::numeric_limits<short>::max());
}

// initInterTab2D(INTER_LINEAR, false): float weights at (fy * 32 + fx) * 4.
const std::vector<float>& bilinear_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(kInterTab * kInterTab * 4);
    float tab1[kInterTab][2];
    const float scale = 1.f / kInterTab;
    for (int i = 0; i < kInterTab; ++i) {
      const float x = static_cast<float>(i) * scale;
      tab1[i][0] = 1.f - x;
      tab1[i][1] = x;
    }
    for (int i = 0; i < kInterTab; ++i) {
      for (int j = 0; j < kInterTab; ++j) {
        for (int k1 = 0; k1 < 2; ++k1) {
          for (int k2 = 0; k2 < 2; ++k2) t[((i * kInterTab + j) * 2 + k1) * 2 + k2] = tab1[i][k1] * tab1[j][k2];
        }
      }
    }
    return t;
  }();
  return table;
}

// warpAffine's inversion of the forward matrix (flags without WARP_INVERSE_MAP).
std::array<double, 6> inverse_of(const cv::Mat& forward_m) {
  std::array<double, 6> m{};
  for (int i = 0; i < 6; ++i) m[i] = forward_m.at<double>(i / 3, i % 3);
  double d = m[0] * m[4] - m[1] * m[3];
  d = d != 0 ? 1. / d : 0;
  const double a11 = m[4] * d, a22 = m[0] * d;
  m[0] = a11;
  m[1] *= -d;
  m[3] *= -d;
  m[4] = a22;
  const double b1 = -m[0] * m[2] - m[1] * m[5];
  const double b2 = -m[3] * m[2] - m[4] * m[5];
  m[2] = b1;
  m[5] = b2;
  return m;
}

}  // namespace

cv::Rect warp_source_rect(const cv::Mat& forward_m, int x_begin, int x_end, int rows, int side) {
  const auto m = inverse_of(forward_m);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (double x : {double(x_begin), double(x_end - 1)}) {
    for (double y : {0.0, double(rows - 1)}) {
      const double sx = m[0] * x + m[1] * y + m[2], sy = m[3] * x + m[4] * y + m[5];
      x0 = std::min(x0, sx), x1 = std::max(x1, sx), y0 = std::min(y0, sy), y1 = std::max(y1, sy);
    }
  }
  const int ix0 = static_cast<int>(std::floor(x0)) - 2, iy0 = static_cast<int>(std::floor(y0)) - 2;
  const int ix1 = static_cast<int>(std::ceil(x1)) + 3, iy1 = static_cast<int>(std::ceil(y1)) + 3;
  return cv::Rect(ix0, iy0, ix1 - ix0, iy1 - iy0) & cv::Rect(0, 0, side, side);
}

void warp_crop_u8(const IndexedCanvas& canvas, const cv::Mat& forward_m, int x_begin, int x_end, int rows,
                  cv::Mat& out) {
  const auto m = inverse_of(forward_m);
  const float* wtab = bilinear_table().data();
  const cv::Mat& ids = canvas.ids();
  const auto& colors = canvas.colors();
  const int w = ids.cols, h = ids.rows;
  thread_local std::vector<int> adelta, bdelta;
  adelta.resize(static_cast<std::size_t>(x_end));
  bdelta.resize(static_cast<std::size_t>(x_end));
  for (int x = 0; x < x_end; ++x) {
    adelta[x] = cv_round(m[0] * x * kAbScale);
    bdelta[x] = cv_round(m[3] * x * kAbScale);
  }
  auto id_at = [&](int px, int py) -> std::uint16_t {
    return (px >= 0 && py >= 0 && px < w && py < h) ? ids.ptr<std::uint16_t>(py)[px] : 0;
  };
  thread_local std::vector<int> x0s, y0s;
  x0s.resize(static_cast<std::size_t>(rows));
  y0s.resize(static_cast<std::size_t>(rows));
  for (int y = 0; y < rows; ++y) {
    x0s[y] = cv_round((m[1] * y + m[2]) * kAbScale) + kRoundDelta;
    y0s[y] = cv_round((m[4] * y + m[5]) * kAbScale) + kRoundDelta;
  }
  // One output pixel, exactly as remapBilinear computes it.
  auto pixel = [&](int x, int y, std::uint8_t* d) {
    const int X = (x0s[y] + adelta[x]) >> (kAbBits - kInterBits);
    const int Y = (y0s[y] + bdelta[x]) >> (kAbBits - kInterBits);
    const int sx = saturate_short(X >> kInterBits), sy = saturate_short(Y >> kInterBits);
    std::uint16_t i0, i1, i2, i3;
    if (sx >= 0 && sy >= 0 && sx + 1 < w && sy + 1 < h) {
      const std::uint16_t* r0 = ids.ptr<std::uint16_t>(sy) + sx;
      const std::uint16_t* r1 = ids.ptr<std::uint16_t>(sy + 1) + sx;
      i0 = r0[0], i1 = r0[1], i2 = r1[0], i3 = r1[1];
    } else if (sx >= w || sx + 1 < 0 || sy >= h || sy + 1 < 0) {
      i0 = i1 = i2 = i3 = 0;
    } else {
      i0 = id_at(sx, sy), i1 = id_at(sx + 1, sy), i2 = id_at(sx, sy + 1), i3 = id_at(sx + 1, sy + 1);
    }
    if ((i0 | i1 | i2 | i3) == 0) {
      d[0] = d[1] = d[2] = 0;
      return;
    }
    const float* wt = wtab + ((Y & (kInterTab - 1)) * kInterTab + (X & (kInterTab - 1))) * 4;
    const double *v0 = colors[i0].data(), *v1 = colors[i1].data(), *v2 = colors[i2].data(), *v3 = colors[i3].data();
    for (int k = 0; k < 3; ++k) {
      const double t = v0[k] * wt[0] + v1[k] * wt[1] + v2[k] * wt[2] + v3[k] * wt[3];
      d[k] = static_cast<std::uint8_t>(t);  // astype('uint8') truncates; t is in [0, 255]
    }
  };
  // Blocks of 8 x 8 output pixels whose source neighbourhood (the continuous inverse image
  // of the block, widened by 2 px for the fixed-point rounding and the +1 neighbours) meets
  // no marked tile are all background: zeroed without a read.
  constexpr int kBlock = 8;
  out.create(rows, x_end - x_begin, CV_8UC3);
  for (int by = 0; by < rows; by += kBlock) {
    const int bh = std::min(kBlock, rows - by);
    for (int bx = x_begin; bx < x_end; bx += kBlock) {
      const int bw = std::min(kBlock, x_end - bx);
      double sx0 = 1e300, sy0 = 1e300, sx1 = -1e300, sy1 = -1e300;
      for (int cx : {bx, bx + bw - 1}) {
        for (int cy : {by, by + bh - 1}) {
          const double fx = m[0] * cx + m[1] * cy + m[2], fy = m[3] * cx + m[4] * cy + m[5];
          sx0 = std::min(sx0, fx), sx1 = std::max(sx1, fx), sy0 = std::min(sy0, fy), sy1 = std::max(sy1, fy);
        }
      }
      bool any = false;
      if (sx1 + 2 >= 0 && sy1 + 2 >= 0 && sx0 - 2 <= w - 1 && sy0 - 2 <= h - 1) {
        const int tx0 = std::clamp(static_cast<int>(std::floor(sx0)) - 2, 0, w - 1) >> IndexedCanvas::kTileShift;
        const int tx1 = std::clamp(static_cast<int>(std::ceil(sx1)) + 2, 0, w - 1) >> IndexedCanvas::kTileShift;
        const int ty0 = std::clamp(static_cast<int>(std::floor(sy0)) - 2, 0, h - 1) >> IndexedCanvas::kTileShift;
        const int ty1 = std::clamp(static_cast<int>(std::ceil(sy1)) + 2, 0, h - 1) >> IndexedCanvas::kTileShift;
        for (int ty = ty0; ty <= ty1 && !any; ++ty) {
          for (int tx = tx0; tx <= tx1 && !any; ++tx) any = canvas.tile_marked(tx, ty);
        }
      }
      for (int y = by; y < by + bh; ++y) {
        std::uint8_t* d = out.ptr<std::uint8_t>(y) + 3 * (bx - x_begin);
        if (!any) {
          std::memset(d, 0, static_cast<std::size_t>(3 * bw));
          continue;
        }
        for (int x = bx; x < bx + bw; ++x, d += 3) pixel(x, y, d);
      }
    }
  }
}

}  // namespace covernet::raster::detail
