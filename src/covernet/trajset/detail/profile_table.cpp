#include "covernet/trajset/detail/profile_table.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset::detail {

namespace {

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

}  // namespace

void check_speed(double speed_mps) {
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) {
    throw InputError(invalid_field("speed_mps", speed_mps, "must be finite and >= 0"));
  }
}

void check_speeds(std::span<const float> speeds_mps, const char* item) {
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) {
    if (!std::isfinite(speeds_mps[i]) || speeds_mps[i] < 0.0f) {
      throw InputError(located("speeds", std::string(item) + " " + std::to_string(i) + ": " +
                                             invalid_field("speed_mps", speeds_mps[i], "must be finite and >= 0")));
    }
  }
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

ProfileTable::ProfileTable(const DynamicSetModel& model, const std::vector<ControlProfile>& profiles,
                           std::span<const float> speeds_mps)
    : model_(model), profile_count_(profiles.size()), horizon_(model.bicycle.horizon) {
  const auto start = std::chrono::steady_clock::now();
  throw_if_invalid("DynamicSetModel", model.validate());
  for (const ControlProfile& p : profiles) throw_if_invalid("ControlProfile", p.validate());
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
    throw InputError("profile table of " + std::to_string(profile_count_) + " profiles x " +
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
        // 0 - x, not -x: where the integration gives x = +0 (a vehicle at rest) its
        // mirror's is +0 too, and materialise must give the integration's bits.
        to[t] = 0.0f - from[t];
        to[horizon_ + t] = from[horizon_ + t];
      }
    }
  }
  seconds_ = seconds_since(start);
}

}  // namespace covernet::trajset::detail
