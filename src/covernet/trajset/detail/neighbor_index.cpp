#include "covernet/trajset/detail/neighbor_index.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::trajset::detail {

namespace {
constexpr std::uint32_t kLeafSize = 24;
}

NeighborIndex::NeighborIndex(const TrajectorySet& set, double epsilon_m)
    : horizon_(set.horizon()),
      stride_(set.stride()),
      epsilon_(static_cast<float>(epsilon_m)),
      squared_tolerance_(squared_tolerance(epsilon_m)),
      original_(set.values()) {
  if (set.size() > std::numeric_limits<std::uint32_t>::max() / 2) {
    throw InputError("NeighborIndex: " + std::to_string(set.size()) + " trajectories: more than " +
                     std::to_string(std::numeric_limits<std::uint32_t>::max() / 2));
  }
  if (set.empty()) return;
  // Key points spread over the horizon, the last one first (it separates most); short
  // horizons repeat points, which costs nothing but a redundant comparison.
  for (std::size_t p = 0; p < kKeyPoints; ++p) {
    key_points_[p] = std::max<std::size_t>(1, (horizon_ * (kKeyPoints - p)) / kKeyPoints) - 1;
  }
  const std::size_t n = set.size();
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), 0u);
  keys_.resize(n * kKeyDims);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t p = 0; p < kKeyPoints; ++p) {
      keys_[i * kKeyDims + 2 * p] = original_[i * stride_ + 2 * key_points_[p]];
      keys_[i * kKeyDims + 2 * p + 1] = original_[i * stride_ + 2 * key_points_[p] + 1];
    }
  }
  // Slack for the rounding of q +- eps in float, a few ulps of the largest coordinate:
  // pruning may only over-include, the exact test decides.
  float max_abs = 0.0f;
  for (float v : keys_) max_abs = std::max(max_abs, std::abs(v));
  prune_margin_ = (max_abs + epsilon_) * 1e-6f + 1e-6f;

  // Build over positions holding original indices; keys are permuted at the end.
  nodes_.reserve(2 * (n / kLeafSize + 1));
  build(0, static_cast<std::uint32_t>(n));

  std::vector<float> keys(n * kKeyDims);
  planar_.resize(n * stride_);
  position_.resize(n);
  for (std::size_t pos = 0; pos < n; ++pos) {
    const std::size_t i = order_[pos];
    position_[i] = static_cast<std::uint32_t>(pos);
    std::copy_n(&keys_[i * kKeyDims], kKeyDims, &keys[pos * kKeyDims]);
    for (std::size_t k = 0; k < horizon_; ++k) {
      planar_[pos * stride_ + k] = original_[i * stride_ + 2 * k];
      planar_[pos * stride_ + horizon_ + k] = original_[i * stride_ + 2 * k + 1];
    }
  }
  keys_ = std::move(keys);
}

std::uint32_t NeighborIndex::build(std::uint32_t begin, std::uint32_t end) {
  const auto id = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{});
  if (end - begin <= kLeafSize) {
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  // Split the widest key dimension at its median.
  std::size_t best_dim = 0;
  float best_spread = -1.0f;
  for (std::size_t d = 0; d < kKeyDims; ++d) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (std::uint32_t pos = begin; pos < end; ++pos) {
      const float v = keys_[order_[pos] * kKeyDims + d];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (hi - lo > best_spread) {
      best_spread = hi - lo;
      best_dim = d;
    }
  }
  if (best_spread <= 0.0f) {  // all keys equal: nothing to split on
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  const std::uint32_t mid = begin + (end - begin) / 2;
  auto key_of = [&](std::uint32_t i) { return keys_[i * kKeyDims + best_dim]; };
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](std::uint32_t a, std::uint32_t b) { return key_of(a) < key_of(b); });
  const float split = key_of(order_[mid]);
  const std::uint32_t left = build(begin, mid);
  const std::uint32_t right = build(mid, end);
  nodes_[id].split_dim = static_cast<std::int32_t>(best_dim);
  nodes_[id].split_value = split;
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

}  // namespace covernet::trajset::detail
