#include "covernet/trajset/distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "covernet/core/error.hpp"
#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

std::optional<Metric> parse_metric(const std::string& name) {
  if (name == "max") return Metric::kMax;
  if (name == "mean") return Metric::kMean;
  if (name == "rms") return Metric::kRms;
  return std::nullopt;
}

std::string metric_name(Metric metric) {
  switch (metric) {
    case Metric::kMax: return "max";
    case Metric::kMean: return "mean";
    case Metric::kRms: return "rms";
  }
  return "?";
}

namespace {
inline float point_distance(const float* a, const float* b) {
  const float dx = a[0] - b[0];
  const float dy = a[1] - b[1];
  return std::sqrt(dx * dx + dy * dy);
}
}  // namespace

double trajectory_distance(std::span<const float> a, std::span<const float> b, Metric metric) {
  return trajectory_distance_bounded(a, b, metric, std::numeric_limits<double>::infinity());
}

double trajectory_distance_bounded(std::span<const float> a, std::span<const float> b,
                                   Metric metric, double bound) {
  if (a.size() != b.size() || a.size() % 2 != 0 || a.empty()) {
    throw InputError("trajectory_distance: trajectories of " + std::to_string(a.size()) + " and " +
                     std::to_string(b.size()) + " values (2 per point, the same number of points)");
  }
  const std::size_t horizon = a.size() / 2;
  const double t_count = static_cast<double>(horizon);
  switch (metric) {
    case Metric::kMax: {
      float worst = 0.0f;
      // The last point usually differs most: test it first to stop early.
      for (std::size_t k = horizon; k-- > 0;) {
        worst = std::max(worst, point_distance(&a[2 * k], &b[2 * k]));
        if (worst > bound) return worst;
      }
      return worst;
    }
    case Metric::kMean: {
      const double stop = bound * t_count;
      double sum = 0.0;
      for (std::size_t k = horizon; k-- > 0;) {
        sum += point_distance(&a[2 * k], &b[2 * k]);
        if (sum > stop) return sum / t_count;
      }
      return sum / t_count;
    }
    case Metric::kRms: {
      const double stop = bound * bound * t_count;
      double sum = 0.0;
      for (std::size_t k = horizon; k-- > 0;) {
        const double d = point_distance(&a[2 * k], &b[2 * k]);
        sum += d * d;
        if (sum > stop) return std::sqrt(sum / t_count);
      }
      return std::sqrt(sum / t_count);
    }
  }
  return 0.0;
}

float squared_tolerance(double epsilon_m) {
  const float eps = static_cast<float>(epsilon_m);
  if (!(eps > 0.0f) || !std::isfinite(eps)) {
    throw InputError("squared_tolerance: " + detail::invalid_field("epsilon_m", epsilon_m, "must be > 0 and finite as float32"));
  }
  float s = eps * eps;
  constexpr float inf = std::numeric_limits<float>::infinity();
  while (std::sqrt(s) > eps) s = std::nextafter(s, 0.0f);
  while (std::sqrt(std::nextafter(s, inf)) <= eps) s = std::nextafter(s, inf);
  return s;
}

}  // namespace covernet::trajset
