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
#include <span>
#include <vector>

#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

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
  void for_each_within(std::span<const float> query, Visit&& visit) const;

  // Calls visit(j) for the neighbours of the set's own trajectory i (i itself included).
  template <typename Visit>
  void for_each_neighbor(std::size_t i, Visit&& visit) const {
    for_each_within(std::span<const float>(original_.data() + i * stride_, stride_), visit);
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

  std::uint32_t build(std::uint32_t begin, std::uint32_t end);
  bool within_exact(const float* query, std::size_t position) const;

  std::size_t horizon_ = 0;
  std::size_t stride_ = 0;
  float epsilon_ = 0.0f;
  float squared_tolerance_ = 0.0f;
  float prune_margin_ = 0.0f;  // tree pruning slack against rounding in q - eps
  std::size_t key_points_[kKeyPoints] = {};
  std::vector<std::uint32_t> order_;  // tree position -> original index
  std::vector<float> keys_;           // tree position -> kKeyDims key coordinates
  std::vector<float> sorted_;         // tree position -> 2*T floats
  std::vector<float> original_;       // original index -> 2*T floats
  std::vector<Node> nodes_;
};

template <typename Visit>
void NeighborIndex::for_each_within(std::span<const float> query, Visit&& visit) const {
  if (nodes_.empty()) return;
  float q_key[kKeyDims];
  for (std::size_t p = 0; p < kKeyPoints; ++p) {
    q_key[2 * p] = query[2 * key_points_[p]];
    q_key[2 * p + 1] = query[2 * key_points_[p] + 1];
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
      const float* key = &keys_[static_cast<std::size_t>(pos) * kKeyDims];
      bool inside = true;
      // A coordinate difference above epsilon alone rules the pair out, exactly:
      // sqrtf(fl(dx*dx)) == |dx| in IEEE arithmetic.
      for (std::size_t d = 0; d < kKeyDims && inside; ++d) {
        inside = std::abs(key[d] - q_key[d]) <= epsilon_;
      }
      if (inside && within_exact(query.data(), pos)) visit(order_[pos]);
    }
  }
}

inline bool NeighborIndex::within_exact(const float* query, std::size_t position) const {
  const float* s = &sorted_[position * stride_];
  for (std::size_t k = 0; k < stride_; k += 2) {
    const float dx = query[k] - s[k];
    const float dy = query[k + 1] - s[k + 1];
    if (dx * dx + dy * dy > squared_tolerance_) return false;
  }
  return true;
}

}  // namespace covernet::trajset
