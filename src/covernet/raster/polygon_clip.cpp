#include "covernet/raster/detail/polygon_clip.hpp"

namespace covernet::raster::detail {

namespace {

using geometry::Vec2;

// One half-plane: keeps points with sign * (coord(p) - bound) <= 0, axis 0 = x, 1 = y.
void clip_half(const std::vector<Vec2>& in, int axis, double bound, double sign, std::vector<Vec2>& out) {
  out.clear();
  const std::size_t n = in.size();
  if (n == 0) return;
  auto coord = [axis](const Vec2& p) { return axis == 0 ? p.x : p.y; };
  auto inside = [&](const Vec2& p) { return sign * (coord(p) - bound) <= 0.0; };
  auto cross = [&](const Vec2& a, const Vec2& b) {
    const double t = (bound - coord(a)) / (coord(b) - coord(a));
    return axis == 0 ? Vec2{bound, a.y + t * (b.y - a.y)} : Vec2{a.x + t * (b.x - a.x), bound};
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = in[i];
    const Vec2& b = in[(i + 1) % n];
    const bool ia = inside(a), ib = inside(b);
    if (ia) out.push_back(a);
    if (ia != ib) out.push_back(cross(a, b));
  }
}

}  // namespace

void clip_ring_to_box(const std::vector<Vec2>& ring, double x_min, double y_min, double x_max, double y_max,
                      std::vector<Vec2>& out) {
  bool all_inside = true;
  for (const Vec2& p : ring) {
    if (p.x < x_min || p.x > x_max || p.y < y_min || p.y > y_max) {
      all_inside = false;
      break;
    }
  }
  if (all_inside) {
    out = ring;
    return;
  }
  thread_local std::vector<Vec2> a, b;
  clip_half(ring, 0, x_min, -1.0, a);
  clip_half(a, 0, x_max, 1.0, b);
  clip_half(b, 1, y_min, -1.0, a);
  clip_half(a, 1, y_max, 1.0, out);
  if (out.size() < 3) out.clear();
}

}  // namespace covernet::raster::detail
