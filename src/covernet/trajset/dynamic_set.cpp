#include "covernet/trajset/dynamic_set.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::trajset {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Integrates `profile` at the speed of knot `knot` into planar floats.
void knot_trajectory_planar(const DynamicSetModel& model, const ControlProfile& profile,
                            std::size_t knot, float* planar) {
  const std::size_t t_count = model.bicycle.horizon;
  constexpr std::size_t kStackPoints = 64;
  float stack[2 * kStackPoints];
  std::vector<float> heap;
  float* xy = stack;
  if (t_count > kStackPoints) {
    heap.resize(2 * t_count);
    xy = heap.data();
  }
  BicycleState start;
  start.speed_mps = knot_speed(knot, model.speed_knots_per_octave);
  integrate_bicycle(model.bicycle, profile, start, xy);
  for (std::size_t t = 0; t < t_count; ++t) {
    planar[t] = xy[2 * t];
    planar[t_count + t] = xy[2 * t + 1];
  }
}

void check_speed(double speed_mps) {
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) {
    throw std::invalid_argument("speed " + std::to_string(speed_mps) +
                                " m/s must be finite and >= 0");
  }
}

}  // namespace

std::string DynamicSetModel::validate() const {
  if (const std::string p = bicycle.validate(); !p.empty()) return p;
  const int n = speed_knots_per_octave;
  if (n < 1 || n > 4096 || (n & (n - 1)) != 0) {
    return "speed_knots_per_octave = " + std::to_string(n) + " must be a power of two in [1, 4096]";
  }
  return {};
}

double knot_speed(std::size_t knot, int knots_per_octave) {
  const auto n = static_cast<std::size_t>(knots_per_octave);
  if (knot < 2 * n) return static_cast<double>(knot) / static_cast<double>(n);
  const std::size_t m = knot - 2 * n;
  const int octave = 1 + static_cast<int>(m / n);
  return std::ldexp(1.0 + static_cast<double>(m % n) / static_cast<double>(n), octave);
}

SpeedKnot speed_knot(float speed_mps, int knots_per_octave) {
  const double v = speed_mps;
  const auto n = static_cast<std::size_t>(knots_per_octave);
  std::size_t knot;
  if (v < 2.0) {
    knot = static_cast<std::size_t>(std::floor(v * static_cast<double>(n)));  // exact: n = 2^p
  } else {
    int exponent = 0;
    std::frexp(v, &exponent);  // v = f 2^exponent, f in [0.5, 1)
    const int octave = exponent - 1;  // v in [2^octave, 2^(octave+1)), octave >= 1
    const double within = std::ldexp(v, -octave) - 1.0;  // [0, 1), exact
    knot = 2 * n + static_cast<std::size_t>(octave - 1) * n +
           static_cast<std::size_t>(std::floor(within * static_cast<double>(n)));
  }
  const double lo = knot_speed(knot, knots_per_octave), hi = knot_speed(knot + 1, knots_per_octave);
  return {knot, static_cast<float>((v - lo) / (hi - lo))};
}

TrajectorySet DynamicSet::materialise(double speed_mps) const {
  check_speed(speed_mps);
  if (const std::string p = model.validate(); !p.empty()) {
    throw std::invalid_argument("DynamicSetModel: " + p);
  }
  if (!fixed.empty() && fixed.horizon() != horizon()) {
    throw std::invalid_argument("DynamicSet: fixed part has " + std::to_string(fixed.horizon()) +
                                " points per trajectory, the model " + std::to_string(horizon()));
  }
  const std::size_t t_count = horizon();
  const SpeedKnot k = speed_knot(static_cast<float>(speed_mps), model.speed_knots_per_octave);
  std::vector<float> xy(size() * 2 * t_count);
  std::vector<float> a(2 * t_count), b(2 * t_count), planar(2 * t_count);
  for (std::size_t p = 0; p < profiles.size(); ++p) {
    knot_trajectory_planar(model, profiles[p], k.knot, a.data());
    knot_trajectory_planar(model, profiles[p], k.knot + 1, b.data());
    interpolate(a.data(), b.data(), k.weight, planar.data(), 2 * t_count);
    for (std::size_t t = 0; t < t_count; ++t) {
      xy[(p * t_count + t) * 2] = planar[t];
      xy[(p * t_count + t) * 2 + 1] = planar[t_count + t];
    }
  }
  std::copy(fixed.values().begin(), fixed.values().end(), xy.begin() + profiles.size() * 2 * t_count);
  return TrajectorySet(size(), t_count, std::move(xy));
}

ProfileTable::ProfileTable(const DynamicSetModel& model, const std::vector<ControlProfile>& profiles,
                           std::span<const float> speeds_mps)
    : model_(model), profile_count_(profiles.size()), horizon_(model.bicycle.horizon) {
  const auto start = std::chrono::steady_clock::now();
  if (const std::string p = model.validate(); !p.empty()) {
    throw std::invalid_argument("DynamicSetModel: " + p);
  }
  for (const ControlProfile& p : profiles) {
    if (const std::string problem = p.validate(); !problem.empty()) {
      throw std::invalid_argument("ControlProfile: " + problem);
    }
  }
  std::vector<std::size_t> knots;
  for (float v : speeds_mps) {
    check_speed(v);
    const std::size_t k = speed_knot(v, model.speed_knots_per_octave).knot;
    if (k + 2 > slot_of_knot_.size()) slot_of_knot_.resize(k + 2, -1);
    for (std::size_t kk : {k, k + 1}) {
      if (slot_of_knot_[kk] < 0) {
        slot_of_knot_[kk] = static_cast<std::int32_t>(knots.size());
        knots.push_back(kk);
      }
    }
  }
  slots_ = knots.size();
  const std::size_t stride = 2 * horizon_;
  const double bytes = 4.0 * static_cast<double>(profile_count_) * static_cast<double>(slots_) * stride;
  if (bytes > 4.0 * 1024 * 1024 * 1024) {
    throw std::invalid_argument("profile table of " + std::to_string(profile_count_) + " profiles x " +
                                std::to_string(slots_) + " speed knots would need " +
                                std::to_string(static_cast<long long>(bytes / (1024.0 * 1024 * 1024))) +
                                " GiB (limit 4): coarsen the grid or the speed knots");
  }
  values_.resize(profile_count_ * slots_ * stride);
  // A profile whose steering is another's negated (left <-> right) drives the mirror image
  // of it: x negated, y equal — bit for bit, since the integration is odd in the steering
  // (sin(-a) = -sin(a) and the series are odd/even). Such profiles copy their mirror's
  // knots instead of integrating: half the work on symmetric grids.
  std::map<std::vector<double>, std::size_t> index_of;
  auto key = [](const ControlProfile& p, double sign) {
    std::vector<double> k{static_cast<double>(p.input)};
    for (const ControlSegment& g : p.segments) {
      k.push_back(g.until_s);
      k.push_back(sign * g.steer + 0.0);  // + 0.0: -0 and 0 are one key
      k.push_back(g.accel_mps2);
    }
    return k;
  };
  std::vector<std::ptrdiff_t> mirror_of(profile_count_, -1);
  for (std::size_t p = 0; p < profile_count_; ++p) {
    const auto found = index_of.find(key(profiles[p], -1.0));
    if (found != index_of.end() && found->second != p) {
      mirror_of[p] = static_cast<std::ptrdiff_t>(found->second);
    } else {
      index_of.emplace(key(profiles[p], 1.0), p);
    }
  }
  const auto total = static_cast<std::ptrdiff_t>(profile_count_ * slots_);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::ptrdiff_t i = 0; i < total; ++i) {
    const std::size_t p = static_cast<std::size_t>(i) / slots_, s = static_cast<std::size_t>(i) % slots_;
    if (mirror_of[p] >= 0) continue;
    knot_trajectory_planar(model_, profiles[p], knots[s], &values_[static_cast<std::size_t>(i) * stride]);
  }
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t pi = 0; pi < static_cast<std::ptrdiff_t>(profile_count_); ++pi) {
    const auto p = static_cast<std::size_t>(pi);
    if (mirror_of[p] < 0) continue;
    const auto m = static_cast<std::size_t>(mirror_of[p]);
    for (std::size_t s = 0; s < slots_; ++s) {
      const float* from = &values_[(m * slots_ + s) * stride];
      float* to = &values_[(p * slots_ + s) * stride];
      for (std::size_t t = 0; t < horizon_; ++t) {
        to[t] = -from[t];
        to[horizon_ + t] = from[horizon_ + t];
      }
    }
  }
  seconds_ = seconds_since(start);
}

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
    throw std::invalid_argument("profile_cover_relation: epsilon " + std::to_string(epsilon_m) +
                                " must be > 0");
  }
  if (speeds_mps.size() != candidates.size()) {
    throw std::invalid_argument("profile_cover_relation: " + std::to_string(speeds_mps.size()) +
                                " speeds for " + std::to_string(candidates.size()) + " candidates");
  }
  const std::size_t n = candidates.size(), n_profiles = table.profile_count();
  const std::size_t t_count = table.horizon();
  if (n > 0 && candidates.horizon() != t_count) {
    throw std::invalid_argument("profile_cover_relation: candidates have " +
                                std::to_string(candidates.horizon()) + " points, the model " +
                                std::to_string(t_count));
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

std::string DynamicCoverOptions::validate() const {
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    return "epsilon_m = " + std::to_string(epsilon_m) + " must be a positive finite distance";
  }
  if (min_new_candidates < 1) return "min_new_candidates = 0 must be >= 1";
  return model.validate();
}

DynamicCoverResult greedy_profile_cover(const CoverRelation& relation,
                                        const DynamicCoverOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) {
    throw std::invalid_argument("DynamicCoverOptions: " + p);
  }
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

DynamicCoverResult prune_profiles(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                  const std::vector<ControlProfile>& profiles,
                                  const DynamicCoverOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) {
    throw std::invalid_argument("DynamicCoverOptions: " + p);
  }
  candidates.check_finite("candidates");
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) {
    if (!std::isfinite(speeds_mps[i]) || speeds_mps[i] < 0.0f) {
      throw InputError("speeds: candidate " + std::to_string(i) + " has speed " +
                       std::to_string(speeds_mps[i]) + " m/s (must be finite and >= 0)");
    }
  }
  const ProfileTable table(options.model, profiles, speeds_mps);
  const CoverRelation relation =
      profile_cover_relation(table, candidates, speeds_mps, options.epsilon_m, options.show_progress);
  DynamicCoverResult result = greedy_profile_cover(relation, options);
  result.table_seconds = table.seconds();
  result.seconds += table.seconds();
  return result;
}

std::vector<float> speeds_from_states(std::span<const float> states, std::size_t n,
                                      const std::string& where) {
  if (states.size() != 3 * n) {
    throw InputError(located(where, "holds " + std::to_string(states.size()) +
                                        " values, expected [" + std::to_string(n) + ", 3]"));
  }
  std::vector<float> speeds(n);
  static const char* const kNames[3] = {"speed", "acceleration", "yaw rate"};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      if (!std::isfinite(states[3 * i + c])) {
        throw InputError(located(where, "row " + std::to_string(i) + ": " + kNames[c] + " is " +
                                            (std::isnan(states[3 * i + c]) ? "NaN" : "infinite")));
      }
    }
    if (states[3 * i] < 0.0f) {
      throw InputError(located(where, "row " + std::to_string(i) + ": speed " +
                                          std::to_string(states[3 * i]) + " m/s is negative"));
    }
    speeds[i] = states[3 * i];
  }
  return speeds;
}

std::vector<double> nearest_in_dynamic_set(const DynamicSet& set, const TrajectorySet& candidates,
                                           std::span<const float> speeds_mps) {
  if (speeds_mps.size() != candidates.size()) {
    throw std::invalid_argument("nearest_in_dynamic_set: speeds and candidates differ in count");
  }
  for (float v : speeds_mps) check_speed(v);  // before the parallel loop: no throw inside
  if (const std::string p = set.model.validate(); !p.empty()) {
    throw std::invalid_argument("DynamicSetModel: " + p);
  }
  const std::size_t n = candidates.size();
  std::vector<double> out(n, std::numeric_limits<double>::infinity());
#pragma omp parallel for schedule(dynamic, 8)
  for (std::size_t i = 0; i < n; ++i) {
    const TrajectorySet elements = set.materialise(speeds_mps[i]);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < elements.size(); ++k) {
      best = std::min(best, trajectory_distance_bounded(candidates.trajectory(i), elements.trajectory(k),
                                                        Metric::kMax, best));
    }
    out[i] = best;
  }
  return out;
}

}  // namespace covernet::trajset
