#include "covernet/trajset/fixed_cover.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <random>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/trajset/detail/neighbor_index.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

using detail::invalid_field;

std::string FixedCoverOptions::validate() const {
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    return invalid_field("epsilon_m", epsilon_m, "must be > 0 and finite");
  }
  if (repeats < 1) return invalid_field("repeats", repeats, "must be >= 1");
  if (min_gain < 1) return invalid_field("min_gain", min_gain, "must be >= 1");
  if (randomized && min_gain > 1) {
    return invalid_field("min_gain", min_gain, "applies to the deterministic greedy only (randomized is set)");
  }
  return {};
}

namespace {

using detail::NeighborIndex;

// Per-candidate state below is kept in the index's tree order ("positions"): the
// neighbours of one candidate sit at nearby positions, so updates stay in cache.
using Count = std::int32_t;

// Number of neighbours of every candidate (itself included): the initial counts.
// Chunked so that progress is reported between parallel sweeps.
std::vector<Count> neighbour_counts(const NeighborIndex& index, bool show_progress) {
  const std::size_t n = index.size();
  std::vector<Count> counts(n, 0);
  Progress progress("cover: counting neighbours", n, show_progress);
  constexpr std::size_t kChunk = 8192;
  for (std::size_t begin = 0; begin < n; begin += kChunk) {
    const auto end = static_cast<std::ptrdiff_t>(std::min(n, begin + kChunk));
#pragma omp parallel for schedule(dynamic, 64)
    for (std::ptrdiff_t i = static_cast<std::ptrdiff_t>(begin); i < end; ++i) {
      Count c = 0;
      index.for_each_neighbor_position(static_cast<std::uint32_t>(i), [&](std::uint32_t) { ++c; });
      counts[static_cast<std::size_t>(i)] = c;
    }
    progress.update(static_cast<std::uint64_t>(end));
  }
  return counts;
}

// Marks j's uncovered neighbours covered and returns them (positions).
std::vector<std::uint32_t> cover_neighbours_of(const NeighborIndex& index, std::uint32_t j,
                                               std::vector<std::uint8_t>& covered) {
  std::vector<std::uint32_t> newly;
  index.for_each_neighbor_position(j, [&](std::uint32_t i) {
    if (!covered[i]) newly.push_back(i);
  });
  for (std::uint32_t i : newly) covered[i] = 1;
  return newly;
}

// counts[k] -= 1 for every neighbour k of every newly covered i: k no longer gains i.
// The sum is order-independent, so the parallel result is deterministic.
void discount(const NeighborIndex& index, const std::vector<std::uint32_t>& newly,
              std::vector<Count>& counts) {
  const auto m = static_cast<std::ptrdiff_t>(newly.size());
  // Small batches (most picks after the first few) run on one thread without atomics:
  // a parallel region per pick costs more than it saves, and far more when the machine
  // is loaded and a spinning thread waits for a descheduled one.
  if (m <= 1024) {
    for (std::uint32_t i : newly) index.for_each_neighbor_position(i, [&](std::uint32_t k) { --counts[k]; });
    return;
  }
#pragma omp parallel for schedule(dynamic, 16)
  for (std::ptrdiff_t a = 0; a < m; ++a) {
    index.for_each_neighbor_position(newly[static_cast<std::size_t>(a)], [&](std::uint32_t k) {
#pragma omp atomic
      counts[k] -= 1;
    });
  }
}

std::vector<std::size_t> deterministic_greedy(const NeighborIndex& index,
                                              std::vector<Count> counts, bool uncovered_only,
                                              std::size_t min_gain, bool show_progress) {
  const std::size_t n = index.size();
  // Max-heap on (count, -original index); entries go stale as counts fall and are
  // refreshed lazily. Since counts only decrease, a popped entry whose count is still
  // current is the true argmax with the lowest index among ties (as numpy's argmax).
  struct Entry {
    Count count;
    std::uint32_t original;
    std::uint32_t position;
  };
  auto less = [](const Entry& a, const Entry& b) {
    return a.count < b.count || (a.count == b.count && a.original > b.original);
  };
  std::vector<Entry> entries(n);
  for (std::uint32_t p = 0; p < n; ++p) entries[p] = {counts[p], index.original_index(p), p};
  std::priority_queue<Entry, std::vector<Entry>, decltype(less)> heap(less, std::move(entries));

  std::vector<std::uint8_t> covered(n, 0);
  std::vector<std::size_t> chosen;
  std::size_t n_covered = 0;
  Progress progress("cover: covered", n, show_progress);
  while (n_covered < n) {
    Entry top = heap.top();
    heap.pop();
    if (uncovered_only && covered[top.position]) continue;  // never a candidate again
    if (top.count != counts[top.position]) {
      top.count = counts[top.position];
      heap.push(top);
      continue;
    }
    // Gains only fall (a candidate's uncovered neighbours only go), so once the best pick
    // covers fewer than min_gain new candidates every later one would too.
    if (static_cast<std::size_t>(top.count) < min_gain) break;
    chosen.push_back(top.original);
    const std::vector<std::uint32_t> newly = cover_neighbours_of(index, top.position, covered);
    n_covered += newly.size();
    discount(index, newly, counts);
    progress.update(n_covered);
  }
  return chosen;
}

// A Fenwick tree over non-negative counts: weighted sampling and point updates in
// O(log n), for the randomized variant.
class WeightTree {
 public:
  using Weight = std::int64_t;  // sums of counts exceed 32 bits on large dense inputs
  explicit WeightTree(std::size_t n) : tree_(n + 1, 0) {}
  void add(std::size_t i, Weight delta) {
    total_ += delta;
    for (std::size_t k = i + 1; k < tree_.size(); k += k & (~k + 1)) tree_[k] += delta;
  }
  Weight total() const { return total_; }
  // The index i with prefix(i) <= r < prefix(i + 1), for 0 <= r < total().
  std::size_t find(Weight r) const {
    std::size_t pos = 0;
    std::size_t step = 1;
    while (step * 2 < tree_.size()) step *= 2;
    for (; step > 0; step /= 2) {
      if (pos + step < tree_.size() && tree_[pos + step] <= r) {
        pos += step;
        r -= tree_[pos];
      }
    }
    return pos;
  }

 private:
  std::vector<Weight> tree_;
  Weight total_ = 0;
};

// Uniform in [0, bound) from a 64-bit engine, by rejection: the same numbers on every
// standard library (std::uniform_int_distribution's algorithm is unspecified).
std::uint64_t uniform_below(std::mt19937_64& engine, std::uint64_t bound) {
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              std::numeric_limits<std::uint64_t>::max() % bound;
  std::uint64_t r;
  do {
    r = engine();
  } while (r >= limit);
  return r % bound;
}

// Weights are kept by original index, so that the bags drawn for a seed do not depend
// on the index's internal order. A candidate's weight is the number of uncovered
// candidates it covers; with uncovered_only, a covered candidate's weight drops to 0.
std::vector<std::size_t> randomized_greedy(const NeighborIndex& index,
                                           const std::vector<Count>& counts, bool uncovered_only,
                                           std::mt19937_64& engine) {
  const std::size_t n = index.size();
  WeightTree weights(n);
  std::vector<Count> weight(n);  // by position, mirrors the tree
  for (std::uint32_t p = 0; p < n; ++p) {
    weight[p] = counts[p];
    weights.add(index.original_index(p), counts[p]);
  }
  std::vector<std::uint8_t> covered(n, 0);
  std::vector<std::size_t> chosen;
  std::size_t n_covered = 0;
  while (n_covered < n) {
    const std::size_t j = weights.find(static_cast<WeightTree::Weight>(
        uniform_below(engine, static_cast<std::uint64_t>(weights.total()))));
    chosen.push_back(j);
    const std::vector<std::uint32_t> newly =
        cover_neighbours_of(index, index.position_of(static_cast<std::uint32_t>(j)), covered);
    n_covered += newly.size();
    if (uncovered_only) {
      for (std::uint32_t i : newly) {
        weights.add(index.original_index(i), -weight[i]);
        weight[i] = 0;
      }
    }
    for (std::uint32_t i : newly) {
      index.for_each_neighbor_position(i, [&](std::uint32_t k) {
        if (uncovered_only && covered[k]) return;  // already out of the draw
        --weight[k];
        weights.add(index.original_index(k), -1);
      });
    }
  }
  return chosen;
}

}  // namespace

FixedCoverResult greedy_cover(const TrajectorySet& candidates, const FixedCoverOptions& options) {
  detail::throw_if_invalid("FixedCoverOptions", options.validate());
  candidates.check_finite("candidates");
  const auto start = std::chrono::steady_clock::now();
  FixedCoverResult result;
  result.n_candidates = candidates.size();
  if (candidates.empty()) return result;

  const NeighborIndex index(candidates, options.epsilon_m);
  std::vector<Count> counts = neighbour_counts(index, options.show_progress);
  for (Count c : counts) result.neighbor_pairs += static_cast<std::uint64_t>(c);

  if (!options.randomized) {
    result.chosen = deterministic_greedy(index, std::move(counts), options.uncovered_only, options.min_gain,
                                         options.show_progress);
  } else {
    std::mt19937_64 engine(options.seed);
    Progress progress("cover: randomized bags", static_cast<std::uint64_t>(options.repeats),
                      options.show_progress);
    for (int r = 0; r < options.repeats; ++r) {
      std::vector<std::size_t> bag = randomized_greedy(index, counts, options.uncovered_only, engine);
      if (r == 0 || bag.size() < result.chosen.size()) result.chosen = std::move(bag);
      progress.update(static_cast<std::uint64_t>(r + 1));
    }
  }
  result.seconds = detail::seconds_since(start);
  return result;
}

SizedCoverResult greedy_cover_of_size(const TrajectorySet& candidates, std::size_t max_size,
                                      FixedCoverOptions options) {
  if (max_size < 1) throw InputError("greedy_cover_of_size: " + invalid_field("max_size", max_size, "must be >= 1"));
  options.epsilon_m = 1.0;  // ignored: checks the other options once, up front
  detail::throw_if_invalid("FixedCoverOptions", options.validate());
  candidates.check_finite("candidates");
  auto cover = [&](double epsilon_m) {
    options.epsilon_m = epsilon_m;
    return greedy_cover(candidates, options).chosen;
  };
  // The smallest positive float32 tolerance: only identical trajectories are within it.
  constexpr double kIdenticalOnly = std::numeric_limits<float>::denorm_min();
  // Every cover fits: the bisection below would end at kIdenticalOnly; go there at once.
  if (candidates.size() <= max_size) return {cover(kIdenticalOnly), 0.0};
  double lo = 0.0, hi = 1.0;
  std::vector<std::size_t> best = cover(hi);
  while (best.size() > max_size && hi < 200.0) {
    lo = hi;
    hi *= 2.0;
    best = cover(hi);
  }
  while (hi - lo > 0.01 * hi) {
    const double mid = 0.5 * (lo + hi);
    // lo is still 0 and every epsilon so far fitted, down to kIdenticalOnly (hi): there
    // is no smaller float32 tolerance.
    if (!(static_cast<float>(mid) > 0.0f)) return {std::move(best), 0.0};
    std::vector<std::size_t> c = cover(mid);
    if (c.size() <= max_size) {
      hi = mid;
      best = std::move(c);
    } else {
      lo = mid;
    }
  }
  return {std::move(best), hi};
}

}  // namespace covernet::trajset
