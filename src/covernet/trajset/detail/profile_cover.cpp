#include "covernet/trajset/detail/profile_cover.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numeric>
#include <queue>
#include <string>

#include "covernet/core/progress.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::trajset::detail {

namespace {

using Float4 = float __attribute__((vector_size(16)));
using Int4 = std::int32_t __attribute__((vector_size(16)));

// Candidates of one knot interval, planar and contiguous, with their weights.
struct KnotGroup {
  std::size_t knot = 0;
  std::size_t begin = 0, end = 0;  // into the sorted candidate arrays
};

// Whether the interpolation a + w d (a, d planar 2T) is within the squared tolerance of
// candidate c (planar 2T) at every point. The arithmetic is that of interpolate() and of
// the float32 distance convention, lane by lane.
inline bool within_interpolated(const float* a, const float* d, float w, const float* c,
                                std::size_t t_count, float limit) {
  const float* ax = a;
  const float* ay = a + t_count;
  const float* dx = d;
  const float* dy = d + t_count;
  const float* cx = c;
  const float* cy = c + t_count;
  // The last point differs most: a cheap scalar test rejects most pairs.
  {
    const std::size_t t = t_count - 1;
    const float ex = (ax[t] + w * dx[t]) - cx[t];
    const float ey = (ay[t] + w * dy[t]) - cy[t];
    if (ex * ex + ey * ey > limit) return false;
  }
  const Float4 w4 = {w, w, w, w};
  const Float4 limit4 = {limit, limit, limit, limit};
  std::size_t end = t_count;
  for (; end >= 4; end -= 4) {
    Float4 vax, vay, vdx, vdy, vcx, vcy;
    std::memcpy(&vax, ax + end - 4, sizeof vax);
    std::memcpy(&vay, ay + end - 4, sizeof vay);
    std::memcpy(&vdx, dx + end - 4, sizeof vdx);
    std::memcpy(&vdy, dy + end - 4, sizeof vdy);
    std::memcpy(&vcx, cx + end - 4, sizeof vcx);
    std::memcpy(&vcy, cy + end - 4, sizeof vcy);
    const Float4 ex = (vax + w4 * vdx) - vcx;
    const Float4 ey = (vay + w4 * vdy) - vcy;
    const Int4 outside = ex * ex + ey * ey > limit4;
    if (outside[0] | outside[1] | outside[2] | outside[3]) return false;
  }
  int outside = 0;
  for (std::size_t t = 0; t < end; ++t) {
    const float ex = (ax[t] + w * dx[t]) - cx[t];
    const float ey = (ay[t] + w * dy[t]) - cy[t];
    outside |= static_cast<int>(ex * ex + ey * ey > limit);
  }
  return outside == 0;
}

}  // namespace

CoverRelation profile_cover_relation(const ProfileTable& table, const TrajectorySet& candidates,
                                     std::span<const float> speeds_mps, double epsilon_m,
                                     bool show_progress) {
  const auto start = std::chrono::steady_clock::now();
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    throw InputError("profile_cover_relation: " + invalid_field("epsilon_m", epsilon_m, "must be > 0 and finite"));
  }
  if (speeds_mps.size() != candidates.size()) {
    throw InputError("profile_cover_relation: " + std::to_string(speeds_mps.size()) + " speeds for " +
                     std::to_string(candidates.size()) + " candidates");
  }
  const std::size_t n = candidates.size(), n_profiles = table.profile_count();
  const std::size_t t_count = table.horizon();
  if (n > 0 && candidates.horizon() != t_count) {
    throw InputError("profile_cover_relation: candidates have " + std::to_string(candidates.horizon()) +
                     " points, the model " + std::to_string(t_count));
  }
  CoverRelation relation;
  relation.n_profiles = n_profiles;
  relation.n_candidates = n;
  relation.offsets.assign(n_profiles + 1, 0);
  if (n == 0 || n_profiles == 0 || t_count == 0) return relation;

  // Candidates sorted by speed (ties by index), planar, grouped by knot.
  const int per_octave = table.model().speed_knots_per_octave;
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<SpeedKnot> knots(n);
  for (std::size_t i = 0; i < n; ++i) knots[i] = speed_knot(speeds_mps[i], per_octave);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return knots[a].knot < knots[b].knot;
  });
  const std::size_t stride = 2 * t_count;
  std::vector<float> planar(n * stride), weight(n);
  std::vector<KnotGroup> groups;
  for (std::size_t pos = 0; pos < n; ++pos) {
    const std::uint32_t i = order[pos];
    const auto traj = candidates.trajectory(i);
    for (std::size_t t = 0; t < t_count; ++t) {
      planar[pos * stride + t] = traj[2 * t];
      planar[pos * stride + t_count + t] = traj[2 * t + 1];
    }
    weight[pos] = knots[i].weight;
    if (groups.empty() || groups.back().knot != knots[i].knot) groups.push_back({knots[i].knot, pos, pos});
    groups.back().end = pos + 1;
  }
  const float limit = squared_tolerance(epsilon_m);

  std::vector<std::vector<std::uint32_t>> rows(n_profiles);
  Progress progress("dynamic: profile x candidate relation", n_profiles, show_progress);
  constexpr std::size_t kChunk = 256;
  for (std::size_t begin = 0; begin < n_profiles; begin += kChunk) {
    const auto end = static_cast<std::ptrdiff_t>(std::min(n_profiles, begin + kChunk));
#pragma omp parallel for schedule(dynamic, 1)
    for (std::ptrdiff_t pi = static_cast<std::ptrdiff_t>(begin); pi < end; ++pi) {
      const auto p = static_cast<std::size_t>(pi);
      std::vector<float> d(stride);
      std::vector<std::uint32_t>& row = rows[p];
      for (const KnotGroup& g : groups) {
        const float* a = table.knot_trajectory(p, g.knot);
        const float* b = table.knot_trajectory(p, g.knot + 1);
        for (std::size_t k = 0; k < stride; ++k) d[k] = b[k] - a[k];
        for (std::size_t pos = g.begin; pos < g.end; ++pos) {
          if (within_interpolated(a, d.data(), weight[pos], &planar[pos * stride], t_count, limit)) {
            row.push_back(order[pos]);
          }
        }
      }
      std::sort(row.begin(), row.end());
    }
    progress.update(static_cast<std::uint64_t>(end));
  }
  for (std::size_t p = 0; p < n_profiles; ++p) relation.offsets[p + 1] = relation.offsets[p] + rows[p].size();
  relation.candidates.resize(relation.offsets.back());
  for (std::size_t p = 0; p < n_profiles; ++p) {
    std::copy(rows[p].begin(), rows[p].end(), relation.candidates.begin() + static_cast<std::ptrdiff_t>(relation.offsets[p]));
  }
  relation.seconds = seconds_since(start);
  return relation;
}

DynamicCoverResult greedy_profile_cover(const CoverRelation& relation,
                                        const DynamicCoverOptions& options) {
  throw_if_invalid("DynamicCoverOptions", options.validate());
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = relation.n_candidates, n_profiles = relation.n_profiles;
  DynamicCoverResult result;
  result.n_candidates = n;
  result.n_profiles = n_profiles;
  result.pairs = relation.offsets.empty() ? 0 : relation.offsets.back();
  result.covered.assign(n, 0);

  // The inverse relation: profiles covering each candidate.
  std::vector<std::uint64_t> inv_offsets(n + 1, 0);
  for (std::uint32_t c : relation.candidates) ++inv_offsets[c + 1];
  for (std::size_t c = 0; c < n; ++c) inv_offsets[c + 1] += inv_offsets[c];
  std::vector<std::uint32_t> inv(relation.candidates.size());
  {
    std::vector<std::uint64_t> fill(inv_offsets.begin(), inv_offsets.end() - 1);
    for (std::size_t p = 0; p < n_profiles; ++p) {
      for (std::uint32_t c : relation.covered_by(p)) inv[fill[c]++] = static_cast<std::uint32_t>(p);
    }
  }
  std::vector<std::int64_t> counts(n_profiles);
  for (std::size_t p = 0; p < n_profiles; ++p) {
    counts[p] = static_cast<std::int64_t>(relation.offsets[p + 1] - relation.offsets[p]);
  }
  // Lazy max-heap on (count, -index), as the fixed cover: counts only fall, so a popped
  // entry whose count is current is the argmax with the lowest index among ties.
  struct Entry {
    std::int64_t count;
    std::uint32_t profile;
  };
  auto less = [](const Entry& a, const Entry& b) {
    return a.count < b.count || (a.count == b.count && a.profile > b.profile);
  };
  std::vector<Entry> entries(n_profiles);
  for (std::size_t p = 0; p < n_profiles; ++p) entries[p] = {counts[p], static_cast<std::uint32_t>(p)};
  std::priority_queue<Entry, std::vector<Entry>, decltype(less)> heap(less, std::move(entries));
  const auto min_new = static_cast<std::int64_t>(options.min_new_candidates);
  while (!heap.empty() && result.n_covered < n) {
    if (options.max_profiles > 0 && result.chosen.size() >= options.max_profiles) break;
    Entry top = heap.top();
    heap.pop();
    if (top.count != counts[top.profile]) {
      top.count = counts[top.profile];
      heap.push(top);
      continue;
    }
    if (top.count < min_new) break;  // the best helps too little; so do all the others
    result.chosen.push_back(top.profile);
    for (std::uint32_t c : relation.covered_by(top.profile)) {
      if (result.covered[c]) continue;
      result.covered[c] = 1;
      ++result.n_covered;
      for (std::uint64_t k = inv_offsets[c]; k < inv_offsets[c + 1]; ++k) --counts[inv[k]];
    }
  }
  result.greedy_seconds = seconds_since(start);
  result.relation_seconds = relation.seconds;
  result.seconds = result.greedy_seconds + relation.seconds;
  return result;
}

}  // namespace covernet::trajset::detail
