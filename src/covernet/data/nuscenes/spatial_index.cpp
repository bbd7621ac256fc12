#include "covernet/data/nuscenes/spatial_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace covernet::data::nuscenes {

void Box::extend(geometry::Vec2 p) {
  x_min = std::min(x_min, p.x);
  y_min = std::min(y_min, p.y);
  x_max = std::max(x_max, p.x);
  y_max = std::max(y_max, p.y);
}

Box Box::empty() {
  constexpr double inf = std::numeric_limits<double>::infinity();
  return {inf, inf, -inf, -inf};
}

namespace {
// The grid never holds more than kMaxCells cells (a wider extent gets larger cells) and
// a box covering more than kMaxCellsPerBox cells is kept aside (GridIndex::large_), so
// that memory stays proportional to the number of boxes whatever their coordinates.
// nuScenes maps (< 4 km at 20 m cells: < 40 000 cells) never reach the first; their
// map-wide drivable_area records are the kind the second keeps aside. Neither changes
// what query() returns.
constexpr double kMaxCells = 1 << 22;
constexpr double kMaxCellsPerBox = 1024;
}  // namespace

GridIndex::GridIndex(const std::vector<Box>& boxes, double cell_size_m)
    : boxes_(boxes), cell_m_(cell_size_m) {
  if (!(cell_size_m > 0.0)) throw std::invalid_argument("GridIndex: cell_size_m must be > 0");
  Box all = Box::empty();
  for (const Box& b : boxes_) {
    if (b.is_empty()) continue;
    if (!std::isfinite(b.x_min) || !std::isfinite(b.y_min) || !std::isfinite(b.x_max) || !std::isfinite(b.y_max)) {
      throw std::invalid_argument("GridIndex: a box has a non-finite bound");
    }
    all.extend({b.x_min, b.y_min});
    all.extend({b.x_max, b.y_max});
  }
  if (all.is_empty()) return;
  x0_ = all.x_min;
  y0_ = all.y_min;
  const auto span_cells = [&](double cell) {
    return (std::floor((all.x_max - x0_) / cell) + 1) * (std::floor((all.y_max - y0_) / cell) + 1);
  };
  while (span_cells(cell_m_) > kMaxCells) cell_m_ *= 2;
  nx_ = static_cast<std::int64_t>(std::floor((all.x_max - x0_) / cell_m_)) + 1;
  ny_ = static_cast<std::int64_t>(std::floor((all.y_max - y0_) / cell_m_)) + 1;
  const auto cells = static_cast<std::size_t>(nx_ * ny_);
  std::vector<std::uint32_t> counts(cells + 1, 0);
  struct Span {
    std::int64_t cx0, cx1, cy0, cy1;
  };
  const auto span_of = [&](const Box& b) {
    return Span{static_cast<std::int64_t>(std::floor((b.x_min - x0_) / cell_m_)),
                static_cast<std::int64_t>(std::floor((b.x_max - x0_) / cell_m_)),
                static_cast<std::int64_t>(std::floor((b.y_min - y0_) / cell_m_)),
                static_cast<std::int64_t>(std::floor((b.y_max - y0_) / cell_m_))};
  };
  const auto is_large = [&](const Span& s) {
    return static_cast<double>(s.cx1 - s.cx0 + 1) * static_cast<double>(s.cy1 - s.cy0 + 1) > kMaxCellsPerBox;
  };
  auto for_cells = [&](const Span& s, auto&& f) {
    for (std::int64_t cy = s.cy0; cy <= s.cy1; ++cy) {
      for (std::int64_t cx = s.cx0; cx <= s.cx1; ++cx) f(static_cast<std::size_t>(cy * nx_ + cx));
    }
  };
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    if (boxes_[i].is_empty()) continue;
    const Span s = span_of(boxes_[i]);
    if (is_large(s)) {
      large_.push_back(static_cast<std::uint32_t>(i));
    } else {
      for_cells(s, [&](std::size_t c) { ++counts[c + 1]; });
    }
  }
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  begin_ = counts;
  items_.resize(counts[cells]);
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    if (boxes_[i].is_empty()) continue;
    const Span s = span_of(boxes_[i]);
    if (!is_large(s)) for_cells(s, [&](std::size_t c) { items_[counts[c]++] = static_cast<std::uint32_t>(i); });
  }
}

std::vector<std::uint32_t> GridIndex::query(const Box& q) const {
  std::vector<std::uint32_t> out;
  if (nx_ == 0 || q.is_empty()) return out;
  for (std::uint32_t i : large_) {
    if (boxes_[i].overlaps(q)) out.push_back(i);
  }
  // Clamped as doubles before the cast: a query far outside (or NaN) casts nothing out
  // of range.
  const auto clamp_cell = [&](double v, double origin, std::int64_t n) {
    const double c = std::floor((v - origin) / cell_m_);
    if (!(c >= 0.0)) return std::int64_t{0};
    return c >= static_cast<double>(n - 1) ? n - 1 : static_cast<std::int64_t>(c);
  };
  // Entirely outside the indexed extent: nothing (clamping would visit border cells,
  // whose boxes the overlap test below rejects anyway).
  if (q.x_max < x0_ || q.y_max < y0_ || q.x_min > x0_ + nx_ * cell_m_ || q.y_min > y0_ + ny_ * cell_m_) {
    return out;
  }
  const std::int64_t cx0 = clamp_cell(q.x_min, x0_, nx_), cx1 = clamp_cell(q.x_max, x0_, nx_);
  const std::int64_t cy0 = clamp_cell(q.y_min, y0_, ny_), cy1 = clamp_cell(q.y_max, y0_, ny_);
  for (std::int64_t cy = cy0; cy <= cy1; ++cy) {
    for (std::int64_t cx = cx0; cx <= cx1; ++cx) {
      const auto c = static_cast<std::size_t>(cy * nx_ + cx);
      for (std::uint32_t k = begin_[c]; k < begin_[c + 1]; ++k) {
        if (boxes_[items_[k]].overlaps(q)) out.push_back(items_[k]);
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace covernet::data::nuscenes
