#include "covernet/trajset/detail/joint_cover.hpp"

#include <chrono>
#include <cstdint>
#include <queue>
#include <stdexcept>

#include "covernet/core/progress.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset::detail {

namespace {

using Count = std::int64_t;

// The candidates -> profiles direction of the relation (compressed rows).
struct ProfilesOfCandidate {
  std::vector<std::uint64_t> offsets;
  std::vector<std::uint32_t> profiles;
  std::span<const std::uint32_t> of(std::size_t candidate) const {
    return {profiles.data() + offsets[candidate], profiles.data() + offsets[candidate + 1]};
  }
};

ProfilesOfCandidate transpose(const CoverRelation& relation) {
  ProfilesOfCandidate t;
  t.offsets.assign(relation.n_candidates + 1, 0);
  for (std::uint32_t c : relation.candidates) ++t.offsets[c + 1];
  for (std::size_t i = 0; i < relation.n_candidates; ++i) t.offsets[i + 1] += t.offsets[i];
  t.profiles.resize(relation.candidates.size());
  std::vector<std::uint64_t> next(t.offsets.begin(), t.offsets.end() - 1);
  for (std::size_t p = 0; p < relation.n_profiles; ++p) {
    for (std::uint32_t c : relation.covered_by(p)) t.profiles[next[c]++] = static_cast<std::uint32_t>(p);
  }
  return t;
}

// A max-heap of (count, lowest id first) with lazily refreshed entries: counts only fall,
// so a popped entry whose count is current is the true argmax.
class LazyMax {
 public:
  explicit LazyMax(const std::vector<Count>& counts) {
    for (std::size_t i = 0; i < counts.size(); ++i) heap_.push({counts[i], static_cast<std::uint32_t>(i)});
  }
  // The current best (id, count), or count -1 when empty.
  std::pair<std::uint32_t, Count> top(const std::vector<Count>& counts) {
    while (!heap_.empty()) {
      Entry e = heap_.top();
      if (e.count == counts[e.id]) return {e.id, e.count};
      heap_.pop();
      e.count = counts[e.id];
      heap_.push(e);
    }
    return {0, -1};
  }

 private:
  struct Entry {
    Count count;
    std::uint32_t id;
  };
  struct Less {
    bool operator()(const Entry& a, const Entry& b) const {
      return a.count < b.count || (a.count == b.count && a.id > b.id);
    }
  };
  std::priority_queue<Entry, std::vector<Entry>, Less> heap_;
};

}  // namespace

JointCoverResult joint_greedy_cover(const CoverRelation& relation, const NeighborIndex& index,
                                    const DynamicCoverOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = index.size();
  if (relation.n_candidates != n) {
    throw std::logic_error("joint_greedy_cover: the relation and the index hold different candidates");
  }
  const ProfilesOfCandidate profiles_of = transpose(relation);
  // Counts of uncovered candidates each element covers. Fixed elements are kept by
  // original candidate index (ties to the lowest, as the fixed cover), the index works in
  // its tree positions.
  std::vector<Count> profile_count(relation.n_profiles), fixed_count(n, 0);
  for (std::size_t p = 0; p < relation.n_profiles; ++p) profile_count[p] = static_cast<Count>(relation.covered_by(p).size());
#pragma omp parallel for schedule(dynamic, 64)
  for (std::ptrdiff_t i = 0; i < static_cast<std::ptrdiff_t>(n); ++i) {
    Count c = 0;
    index.for_each_neighbor_position(index.position_of(static_cast<std::uint32_t>(i)), [&](std::uint32_t) { ++c; });
    fixed_count[static_cast<std::size_t>(i)] = c;
  }
  LazyMax best_profile(profile_count), best_fixed(fixed_count);

  JointCoverResult result;
  result.covered_by_profiles.assign(n, 0);
  std::vector<std::uint8_t> covered(n, 0);
  std::vector<std::uint32_t> newly;
  std::size_t n_covered = 0;
  Progress progress("hybrid (joint): covered", n, options.show_progress);
  const auto min_new = static_cast<Count>(options.min_new_candidates);
  while (n_covered < n) {
    const auto [p, p_count] = best_profile.top(profile_count);
    const auto [f, f_count] = best_fixed.top(fixed_count);
    newly.clear();
    const bool profiles_left = options.max_profiles == 0 || result.profiles.size() < options.max_profiles;
    const bool pick_profile = profiles_left && p_count > 0 && p_count >= min_new && p_count >= f_count;
    if (pick_profile) {
      result.picks.push_back({true, p});
      result.profiles.push_back(p);
      for (std::uint32_t c : relation.covered_by(p)) {
        if (!covered[c]) newly.push_back(c);
      }
      for (std::uint32_t c : newly) result.covered_by_profiles[c] = 1;
    } else {
      result.picks.push_back({false, f});
      result.fixed.push_back(f);
      index.for_each_neighbor_position(index.position_of(f), [&](std::uint32_t k) {
        const std::uint32_t c = index.original_index(k);
        if (!covered[c]) newly.push_back(c);
      });
    }
    for (std::uint32_t c : newly) covered[c] = 1;
    n_covered += newly.size();
    // No element gains a candidate that is covered now. Sums are order-independent, so the
    // parallel result is deterministic; small batches (most picks) stay on one thread, as
    // in the fixed cover.
    const auto m = static_cast<std::ptrdiff_t>(newly.size());
    if (m <= 1024) {
      for (std::uint32_t c : newly) {
        for (std::uint32_t q : profiles_of.of(c)) --profile_count[q];
        index.for_each_neighbor_position(index.position_of(c),
                                         [&](std::uint32_t k) { --fixed_count[index.original_index(k)]; });
      }
    } else {
#pragma omp parallel for schedule(dynamic, 16)
      for (std::ptrdiff_t a = 0; a < m; ++a) {
        const std::uint32_t c = newly[static_cast<std::size_t>(a)];
        for (std::uint32_t q : profiles_of.of(c)) {
#pragma omp atomic
          profile_count[q] -= 1;
        }
        index.for_each_neighbor_position(index.position_of(c), [&](std::uint32_t k) {
#pragma omp atomic
          fixed_count[index.original_index(k)] -= 1;
        });
      }
    }
    progress.update(n_covered);
  }
  result.seconds = seconds_since(start);
  return result;
}

namespace {

// Calls f(candidate) for each candidate a pick covers.
template <class F>
void for_each_covered(const CoverRelation& relation, const NeighborIndex& index, const JointPick& pick, F&& f) {
  if (pick.profile) {
    for (std::uint32_t c : relation.covered_by(pick.id)) f(c);
  } else {
    index.for_each_neighbor_position(index.position_of(static_cast<std::uint32_t>(pick.id)),
                                     [&](std::uint32_t k) { f(index.original_index(k)); });
  }
}

}  // namespace

void drop_redundant_picks(const CoverRelation& relation, const NeighborIndex& index, JointCoverResult& result) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = index.size();
  // How many kept picks cover each candidate.
  std::vector<std::uint32_t> times(n, 0);
  for (const JointPick& pick : result.picks) for_each_covered(relation, index, pick, [&](std::uint32_t c) { ++times[c]; });
  std::vector<std::uint8_t> keep(result.picks.size(), 1);
  for (std::size_t k = result.picks.size(); k-- > 0;) {
    bool redundant = true;
    for_each_covered(relation, index, result.picks[k], [&](std::uint32_t c) { redundant = redundant && times[c] >= 2; });
    if (!redundant) continue;
    keep[k] = 0;
    for_each_covered(relation, index, result.picks[k], [&](std::uint32_t c) { --times[c]; });
  }
  std::vector<JointPick> kept;
  result.profiles.clear();
  result.fixed.clear();
  result.covered_by_profiles.assign(n, 0);
  std::vector<std::uint8_t> covered(n, 0);
  for (std::size_t k = 0; k < result.picks.size(); ++k) {
    if (!keep[k]) continue;
    const JointPick& pick = result.picks[k];
    kept.push_back(pick);
    (pick.profile ? result.profiles : result.fixed).push_back(pick.id);
    for_each_covered(relation, index, pick, [&](std::uint32_t c) {
      if (covered[c]) return;
      covered[c] = 1;
      result.covered_by_profiles[c] = pick.profile ? 1 : 0;
    });
  }
  result.dropped += result.picks.size() - kept.size();
  result.picks = std::move(kept);
  result.seconds += seconds_since(start);
}

}  // namespace covernet::trajset::detail
