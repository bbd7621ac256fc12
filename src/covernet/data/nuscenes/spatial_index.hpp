#pragma once
// A uniform grid over axis-aligned boxes, so that "which elements lie in this box"
// visits only the cells the box covers and the elements registered there:
// O(cells in view + elements in view), not O(map). Built once per map layer.

#include <cstdint>
#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::data::nuscenes {

// An axis-aligned box in global metres; closed (touching boxes overlap).
struct Box {
  double x_min = 0.0, y_min = 0.0, x_max = 0.0, y_max = 0.0;

  static Box around(geometry::Vec2 centre, double half_width_m, double half_height_m) {
    return {centre.x - half_width_m, centre.y - half_height_m, centre.x + half_width_m,
            centre.y + half_height_m};
  }
  bool overlaps(const Box& o) const {
    return x_min <= o.x_max && o.x_min <= x_max && y_min <= o.y_max && o.y_min <= y_max;
  }
  bool contains(geometry::Vec2 p) const {
    return p.x >= x_min && p.x <= x_max && p.y >= y_min && p.y <= y_max;
  }
  void extend(geometry::Vec2 p);
  static Box empty();  // extends to the first point it is given
  bool is_empty() const { return x_min > x_max; }
};

class GridIndex {
 public:
  GridIndex() = default;
  // Indexes boxes[i] as element i; cell_size_m > 0. Empty boxes are never returned.
  GridIndex(const std::vector<Box>& boxes, double cell_size_m);

  // Elements whose box overlaps `query`, ascending, each once.
  std::vector<std::uint32_t> query(const Box& query) const;
  std::size_t size() const { return boxes_.size(); }

 private:
  std::vector<Box> boxes_;
  double cell_m_ = 1.0;
  double x0_ = 0.0, y0_ = 0.0;
  std::int64_t nx_ = 0, ny_ = 0;
  // CSR: elements of cell c are items_[begin_[c] .. begin_[c + 1]).
  std::vector<std::uint32_t> begin_, items_;
  // Elements whose box covers more than kMaxCellsPerBox cells: tested on every query
  // instead of being registered in each cell (bounded memory for any input).
  std::vector<std::uint32_t> large_;
};

}  // namespace covernet::data::nuscenes
