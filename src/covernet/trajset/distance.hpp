#pragma once
// Distances between two trajectories of the same horizon, from the point-wise L2
// distances d_t = |a_t - b_t| (paper §3.2 and its distance-function ablation):
//   max  = max_t d_t                 (the paper's coverage metric delta)
//   mean = (1/T) sum_t d_t           (the default ground-truth matching, = ADE)
//   rms  = sqrt((1/T) sum_t d_t^2)
//
// Point-wise distances are computed in float32 exactly as numpy does on float32 arrays
// (sqrt of dx*dx + dy*dy), and "within epsilon" compares in float32 too, so that a cover
// built here equals the numpy reference's bit for bit, and a cover always covers what
// it claims when coverage is measured again.

#include <cstddef>
#include <optional>
#include <span>
#include <string>

namespace covernet::trajset {

enum class Metric { kMax, kMean, kRms };

// "max" | "mean" | "rms"; nullopt for anything else.
std::optional<Metric> parse_metric(const std::string& name);
std::string metric_name(Metric metric);

// The distance between two trajectories of 2*T floats each (x0, y0, x1, y1, ...).
double trajectory_distance(std::span<const float> a, std::span<const float> b, Metric metric);

// The same, but stops early and returns a value > `bound` as soon as the distance is
// known to exceed `bound`: the inner loop of nearest-element searches.
double trajectory_distance_bounded(std::span<const float> a, std::span<const float> b,
                                   Metric metric, double bound);

// True when the float32 distance `d` is within tolerance `epsilon_m` as float32.
inline bool within(double d, double epsilon_m) {
  return static_cast<float>(d) <= static_cast<float>(epsilon_m);
}

// The largest float s with sqrtf(s) <= epsilon (as float32): a squared point distance
// dx*dx + dy*dy (float32) is within epsilon exactly when it is <= this threshold.
float squared_tolerance(double epsilon_m);

}  // namespace covernet::trajset
