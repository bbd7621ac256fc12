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

GridIndex::GridIndex(const std::vector<Box>& boxes, double cell_size_m)
    : boxes_(boxes), cell_m_(cell_size_m) {
  if (!(cell_size_m > 0.0)) throw std::invalid_argument("GridIndex: cell_size_m must be > 0");
  Box all = Box::empty();
  for (const Box& b : boxes_) {
    if (b.is_empty()) continue;
    all.extend({b.x_min, b.y_min});
    all.extend({b.x_max, b.y_max});
  }
  if (all.is_empty()) return;
  x0_ = all.x_min;
  y0_ = all.y_min;
  nx_ = static_cast<std::int64_t>(std::floor((all.x_max - x0_) / cell_m_)) + 1;
  ny_ = static_cast<std::int64_t>(std::floor((all.y_max - y0_) / cell_m_)) + 1;
  const auto cells = static_cast<std::size_t>(nx_ * ny_);
  std::vector<std::uint32_t> counts(cells + 1, 0);
  auto for_cells = [&](const Box& b, auto&& f) {
    const auto cx0 = static_cast<std::int64_t>(std::floor((b.x_min - x0_) / cell_m_));
    const auto cx1 = static_cast<std::int64_t>(std::floor((b.x_max - x0_) / cell_m_));
    const auto cy0 = static_cast<std::int64_t>(std::floor((b.y_min - y0_) / cell_m_));
    const auto cy1 = static_cast<std::int64_t>(std::floor((b.y_max - y0_) / cell_m_));
    for (std::int64_t cy = cy0; cy <= cy1; ++cy) {
      for (std::int64_t cx = cx0; cx <= cx1; ++cx) f(static_cast<std::size_t>(cy * nx_ + cx));
    }
  };
  for (const Box& b : boxes_) {
    if (!b.is_empty()) for_cells(b, [&](std::size_t c) { ++counts[c + 1]; });
  }
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  begin_ = counts;
  items_.resize(counts[cells]);
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    if (!boxes_[i].is_empty()) {
      for_cells(boxes_[i], [&](std::size_t c) { items_[counts[c]++] = static_cast<std::uint32_t>(i); });
    }
  }
}

std::vector<std::uint32_t> GridIndex::query(const Box& q) const {
  std::vector<std::uint32_t> out;
  if (nx_ == 0 || q.is_empty()) return out;
  const auto clamp_x = [&](double x) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - x0_) / cell_m_)), 0, nx_ - 1);
  };
  const auto clamp_y = [&](double y) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((y - y0_) / cell_m_)), 0, ny_ - 1);
  };
  // Entirely outside the indexed extent: nothing (clamping would visit border cells,
  // whose boxes the overlap test below rejects anyway).
  if (q.x_max < x0_ || q.y_max < y0_ || q.x_min > x0_ + nx_ * cell_m_ || q.y_min > y0_ + ny_ * cell_m_) {
    return out;
  }
  const std::int64_t cx0 = clamp_x(q.x_min), cx1 = clamp_x(q.x_max);
  const std::int64_t cy0 = clamp_y(q.y_min), cy1 = clamp_y(q.y_max);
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
