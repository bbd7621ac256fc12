#include "covernet/trajset/dynamic_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "covernet/core/error.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/detail/profile_cover.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/distance.hpp"

namespace covernet::trajset {

using detail::invalid_field;
using detail::throw_if_invalid;

std::string DynamicSetModel::validate() const {
  if (const std::string p = bicycle.validate(); !p.empty()) return p;
  const int n = speed_knots_per_octave;
  if (n < 1 || n > 4096 || (n & (n - 1)) != 0) {
    return invalid_field("speed_knots_per_octave", n, "must be a power of two in [1, 4096]");
  }
  return {};
}

TrajectorySet DynamicSet::materialise(double speed_mps) const {
  detail::check_speed(speed_mps);
  const float speed = static_cast<float>(speed_mps);
  return TrajectorySet(size(), horizon(), materialise_many({&speed, 1}));
}

std::vector<float> DynamicSet::materialise_many(std::span<const float> speeds_mps) const {
  for (float v : speeds_mps) detail::check_speed(v);
  throw_if_invalid("DynamicSetModel", model.validate());
  if (!fixed.empty() && fixed.horizon() != horizon()) {
    throw InputError("DynamicSet: fixed part has " + std::to_string(fixed.horizon()) +
                     " points per trajectory, the model " + std::to_string(horizon()));
  }
  const detail::ProfileTable table(model, profiles, speeds_mps);
  const std::size_t t_count = horizon(), stride = 2 * t_count, per_set = size() * stride;
  const auto batch = static_cast<std::ptrdiff_t>(speeds_mps.size());
  std::vector<float> xy(speeds_mps.size() * per_set);
#pragma omp parallel for schedule(static) if (batch > 1)
  for (std::ptrdiff_t b = 0; b < batch; ++b) {
    float* out = xy.data() + static_cast<std::size_t>(b) * per_set;
    const detail::SpeedKnot k = detail::speed_knot(speeds_mps[static_cast<std::size_t>(b)],
                                                   model.speed_knots_per_octave);
    std::vector<float> planar(stride);
    for (std::size_t p = 0; p < profiles.size(); ++p) {
      detail::interpolate(table.knot_trajectory(p, k.knot), table.knot_trajectory(p, k.knot + 1), k.weight,
                          planar.data(), stride);
      for (std::size_t t = 0; t < t_count; ++t) {
        out[(p * t_count + t) * 2] = planar[t];
        out[(p * t_count + t) * 2 + 1] = planar[t_count + t];
      }
    }
    std::copy(fixed.values().begin(), fixed.values().end(), out + profiles.size() * stride);
  }
  return xy;
}

std::string DynamicCoverOptions::validate() const {
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    return invalid_field("epsilon_m", epsilon_m, "must be > 0 and finite");
  }
  if (min_new_candidates < 1) return invalid_field("min_new_candidates", min_new_candidates, "must be >= 1");
  return model.validate();
}

DynamicCoverResult prune_profiles(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                  const std::vector<ControlProfile>& profiles,
                                  const DynamicCoverOptions& options) {
  throw_if_invalid("DynamicCoverOptions", options.validate());
  candidates.check_finite("candidates");
  detail::check_speeds(speeds_mps, "candidate");
  const detail::ProfileTable table(options.model, profiles, speeds_mps);
  const detail::CoverRelation relation =
      detail::profile_cover_relation(table, candidates, speeds_mps, options.epsilon_m, options.show_progress);
  DynamicCoverResult result = detail::greedy_profile_cover(relation, options);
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
  if (set.size() == 0) {  // nothing is near: every candidate is infinitely far (speeds still checked)
    set.materialise_many(speeds_mps);
    return std::vector<double>(candidates.size(), std::numeric_limits<double>::infinity());
  }
  return coverage_of_dynamic_set(set, candidates, speeds_mps, {}, Metric::kMax, /*show_progress=*/false)
      .nearest.distance_m;
}

}  // namespace covernet::trajset