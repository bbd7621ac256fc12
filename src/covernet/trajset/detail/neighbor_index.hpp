#pragma once
// Finds, for a trajectory, every trajectory of a set within epsilon under the max
// point-wise L2 distance — the "covers" relation of the greedy cover — without looking
// at all of them. Being within epsilon at every point implies |dx|, |dy| <= epsilon at a
// few key points, so a k-d tree over those key coordinates (6 dimensions: three points
// spread over the horizon, the last included) yields a small box of candidates, and
// each is then tested exactly, in float32 as the numpy reference does.
//
// The index keeps a copy of the trajectories in tree order for locality (K * T * 8
// bytes) and nothing per pair: memory stays O(K) however dense the data.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset::detail {

class NeighborIndex {
 public:
  static constexpr std::size_t kKeyPoints = 3;
  static constexpr std::size_t kKeyDims = 2 * kKeyPoints;

  // Indexes `set` (which must outlive nothing: the index keeps its own copy) for
  // queries at tolerance `epsilon_m` > 0.
  NeighborIndex(const TrajectorySet& set, double epsilon_m);

  std::size_t size() const { return order_.size(); }
  std::size_t horizon() const { return horizon_; }

  // Calls visit(j) for every trajectory j of the set with max_t |q_t - s_j,t| <= epsilon,
  // where `query` holds 2*T floats. Order of calls is unspecified.
  template <typename Visit>
  void for_each_within(std::span<const float> query, Visit&& visit) const {
    for_each_position_within(query, [&](std::uint32_t pos) { visit(order_[pos]); });
  }

  // Calls visit(j) for the neighbours of the set's own trajectory i (i itself included).
  template <typename Visit>
  void for_each_neighbor(std::size_t i, Visit&& visit) const {
    for_each_position_within(std::span<const float>(original_.data() + i * stride_, stride_),
                             [&](std::uint32_t pos) { visit(order_[pos]); });
  }

  // The same in tree order. Trajectories are stored sorted along the tree, so the
  // neighbours of one trajectory sit at nearby positions: per-trajectory state kept in
  // tree order (the greedy cover's counts) is touched with good locality.
  std::uint32_t original_index(std::uint32_t position) const { return order_[position]; }
  std::uint32_t position_of(std::uint32_t original) const { return position_[original]; }
  template <typename Visit>
  void for_each_neighbor_position(std::uint32_t position, Visit&& visit) const {
    const float* xs = &planar_[static_cast<std::size_t>(position) * stride_];
    for_each_position_within_planar(xs, xs + horizon_, visit);
  }

 private:
  struct Node {
    // Interior: split dimension and value, children. Leaf: split_dim = -1, and the
    // positions [begin, end) in tree order.
    std::int32_t split_dim = -1;
    float split_value = 0.0f;
    std::uint32_t left = 0, right = 0;
    std::uint32_t begin = 0, end = 0;
  };

  // Queries take trajectories in planar form: T x values, then T y values.
  template <typename Visit>
  void for_each_position_within(std::span<const float> query, Visit&& visit) const;
  template <typename Visit>
  void for_each_position_within_planar(const float* qx, const float* qy, Visit&& visit) const;
  std::uint32_t build(std::uint32_t begin, std::uint32_t end);
  bool within_exact(const float* qx, const float* qy, std::size_t position) const;

  std::size_t horizon_ = 0;
  std::size_t stride_ = 0;
  float epsilon_ = 0.0f;
  float squared_tolerance_ = 0.0f;
  float prune_margin_ = 0.0f;  // tree pruning slack against rounding in q - eps
  std::size_t key_points_[kKeyPoints] = {};
  std::vector<std::uint32_t> order_;     // tree position -> original index
  std::vector<std::uint32_t> position_;  // original index -> tree position
  std::vector<float> keys_;           // tree position -> kKeyDims key coordinates
  std::vector<float> planar_;         // tree position -> T x values, then T y values
  std::vector<float> original_;       // original index -> 2*T floats
  std::vector<Node> nodes_;
};

template <typename Visit>
void NeighborIndex::for_each_position_within(std::span<const float> query, Visit&& visit) const {
  constexpr std::size_t kStackPoints = 64;
  float stack_buffer[2 * kStackPoints];
  std::vector<float> heap_buffer;
  float* planar = stack_buffer;
  if (horizon_ > kStackPoints) {
    heap_buffer.resize(2 * horizon_);
    planar = heap_buffer.data();
  }
  for (std::size_t k = 0; k < horizon_; ++k) {
    planar[k] = query[2 * k];
    planar[horizon_ + k] = query[2 * k + 1];
  }
  for_each_position_within_planar(planar, planar + horizon_, visit);
}

template <typename Visit>
void NeighborIndex::for_each_position_within_planar(const float* qx, const float* qy,
                                                    Visit&& visit) const {
  if (nodes_.empty()) return;
  float q_key[kKeyDims];
  for (std::size_t p = 0; p < kKeyPoints; ++p) {
    q_key[2 * p] = qx[key_points_[p]];
    q_key[2 * p + 1] = qy[key_points_[p]];
  }
  const float reach = epsilon_ + prune_margin_;
  std::uint32_t stack[64];
  std::size_t top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (node.split_dim >= 0) {
      const float q = q_key[node.split_dim];
      // Left holds keys <= split_value, right keys >= split_value.
      if (q + reach >= node.split_value) stack[top++] = node.right;
      if (q - reach <= node.split_value) stack[top++] = node.left;
      continue;
    }
    for (std::uint32_t pos = node.begin; pos < node.end; ++pos) {
      if (within_exact(qx, qy, pos)) visit(pos);
    }
  }
}

// The arithmetic is the scalar float32 arithmetic of the reference, lane by lane:
// four points at a time with the compiler's portable vector types (SSE on x86-64,
// NEON on arm64), the first T mod 4 points one by one.
inline bool NeighborIndex::within_exact(const float* qx, const float* qy,
                                        std::size_t position) const {
  using Float4 = float __attribute__((vector_size(16)));
  using Int4 = std::int32_t __attribute__((vector_size(16)));
  const float* sx = &planar_[position * stride_];
  const float* sy = sx + horizon_;
  const float limit = squared_tolerance_;
  const Float4 limit4 = {limit, limit, limit, limit};
  // Whole blocks of four from the end of the horizon backwards: the last points differ
  // most, so a pair that is not within epsilon usually fails on the first block.
  std::size_t end = horizon_;
  for (; end >= 4; end -= 4) {
    Float4 ax, ay, bx, by;
    std::memcpy(&ax, qx + end - 4, sizeof ax);
    std::memcpy(&ay, qy + end - 4, sizeof ay);
    std::memcpy(&bx, sx + end - 4, sizeof bx);
    std::memcpy(&by, sy + end - 4, sizeof by);
    const Float4 dx = ax - bx;
    const Float4 dy = ay - by;
    const Int4 outside4 = dx * dx + dy * dy > limit4;
    if (outside4[0] | outside4[1] | outside4[2] | outside4[3]) return false;
  }
  int outside = 0;
  for (std::size_t k = 0; k < end; ++k) {
    const float dx = qx[k] - sx[k];
    const float dy = qy[k] - sy[k];
    outside |= static_cast<int>(dx * dx + dy * dy > limit);
  }
  return outside == 0;
}

}  // namespace covernet::trajset::detail
