#include "covernet/trajset/augment.hpp"

#include <cmath>
#include <numbers>

#include "covernet/core/error.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

std::string AugmentOptions::validate() const {
  for (std::size_t i = 0; i < scales.size(); ++i) {
    const double k = scales[i];
    if (!(k > 0.0) || !std::isfinite(k) || k == 1.0) {
      return detail::invalid_field("scales[" + std::to_string(i) + "]", k, "must be finite, > 0 and not 1");
    }
  }
  for (std::size_t i = 0; i < rotations_deg.size(); ++i) {
    const double d = rotations_deg[i];
    if (!std::isfinite(d) || !(std::abs(d) <= 45.0) || d == 0.0) {
      return detail::invalid_field("rotations_deg[" + std::to_string(i) + "]", d,
                                   "must be finite, within +-45 and not 0");
    }
  }
  return "";
}

AugmentedFutures augment_futures(const TrajectorySet& futures, std::span<const float> states,
                                 const AugmentOptions& options) {
  detail::throw_if_invalid("AugmentOptions", options.validate());
  const std::size_t n = futures.size(), stride = futures.stride();
  if (states.size() != 3 * n) {
    throw InputError("augment_futures: " + std::to_string(states.size()) + " state values for " + std::to_string(n) +
                     " futures (3 each: speed, accel, yaw rate)");
  }
  const std::size_t variants = options.variants();
  if (static_cast<double>(variants) * static_cast<double>(n) > 2147483648.0) {
    throw InputError("augment_futures: " + std::to_string(variants) + " variants of " + std::to_string(n) +
                     " futures are more than 2^31");
  }
  std::vector<double> scales{1.0}, rotations{0.0};
  scales.insert(scales.end(), options.scales.begin(), options.scales.end());
  rotations.insert(rotations.end(), options.rotations_deg.begin(), options.rotations_deg.end());
  std::vector<float> xy;
  xy.reserve(variants * n * stride);
  AugmentedFutures out;
  out.states.reserve(variants * n * 3);
  for (int m = 0; m < (options.mirror ? 2 : 1); ++m) {
    const double sx = m == 1 ? -1.0 : 1.0;
    for (double k : scales) {
      for (double d : rotations) {
        const double a = d * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
        for (std::size_t i = 0; i < n; ++i) {
          const auto f = futures.trajectory(i);
          for (std::size_t t = 0; t < futures.horizon(); ++t) {
            const double x = sx * k * static_cast<double>(f[2 * t]), y = k * static_cast<double>(f[2 * t + 1]);
            xy.push_back(static_cast<float>(c * x - s * y));
            xy.push_back(static_cast<float>(s * x + c * y));
          }
          out.states.push_back(static_cast<float>(k * static_cast<double>(states[3 * i])));
          out.states.push_back(static_cast<float>(k * static_cast<double>(states[3 * i + 1])));
          out.states.push_back(static_cast<float>(sx * static_cast<double>(states[3 * i + 2])));
        }
      }
    }
  }
  out.futures = TrajectorySet(variants * n, futures.horizon(), std::move(xy));
  return out;
}

AugmentedSpeeds augment_with_speeds(const TrajectorySet& futures, std::span<const float> speeds_mps,
                                    const AugmentOptions& options) {
  if (speeds_mps.size() != futures.size()) {
    throw InputError("augment_with_speeds: " + std::to_string(speeds_mps.size()) + " speeds for " +
                     std::to_string(futures.size()) + " futures");
  }
  AugmentedSpeeds out;
  if (options.empty()) {
    out.futures = futures;
    out.speeds_mps.assign(speeds_mps.begin(), speeds_mps.end());
    return out;
  }
  std::vector<float> states(3 * futures.size(), 0.0f);
  for (std::size_t i = 0; i < futures.size(); ++i) states[3 * i] = speeds_mps[i];
  AugmentedFutures a = augment_futures(futures, states, options);
  out.futures = std::move(a.futures);
  out.speeds_mps.resize(out.futures.size());
  for (std::size_t i = 0; i < out.speeds_mps.size(); ++i) out.speeds_mps[i] = a.states[3 * i];
  return out;
}

}  // namespace covernet::trajset
