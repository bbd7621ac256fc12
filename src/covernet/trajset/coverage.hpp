#pragma once
// How well a trajectory set covers held-out trajectories: for each trajectory, the
// distance to its nearest set element under a metric; coverage at epsilon is the
// fraction whose nearest element is within epsilon (float32 comparison, as the cover).
// A dynamic or hybrid set is measured at each trajectory's own speed (coverage_of_dynamic_set).

#include <cstddef>
#include <span>
#include <vector>

#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

struct Nearest {
  std::vector<double> distance_m;    // per trajectory, to its nearest set element
  std::vector<std::size_t> element;  // per trajectory, that element's index
};

// Exhaustive nearest-element search (with early stopping per pair), in parallel.
// Throws InputError when horizons differ or the set is empty.
Nearest nearest_elements(const TrajectorySet& set, const TrajectorySet& trajectories,
                         Metric metric, bool show_progress = true);

// Fraction of the distances within each epsilon by distance.hpp's `within` (float32: d is
// covered when float(d) <= float(epsilon), so 2.0000000001 m is within 2 m, as the cover
// itself decides); 0 when there are no distances.
std::vector<double> coverage_at(std::span<const double> nearest_distance_m,
                                const std::vector<double>& epsilons_m);
// The same for nearest.distance_m.
std::vector<double> coverage_at(const Nearest& nearest, const std::vector<double>& epsilons_m);

// numpy's default quantile (np.quantile / np.percentile, method "linear"): of n values
// sorted ascending, at h = (n - 1) q, v[floor h] + g (v[floor h + 1] - v[floor h]) with
// g = h - floor h, evaluated as numpy's _lerp does (b - (b - a)(1 - g) when g >= 0.5), so
// np.quantile(values, q) comes out bit for bit (np.percentile(values, 10) is q = 0.1).
// Throws InputError when `sorted_values` is empty or q is not in [0, 1].
double quantile_linear(std::span<const double> sorted_values, double q);

// The distribution of nearest distances, metres. Quantiles by quantile_linear; the mean
// is the plain double sum over n (numpy sums pairwise: it may differ in the last bits).
// With no distances, count is 0 and every value is NaN.
struct DistanceSummary {
  std::size_t count = 0;
  double min_m = 0.0, p10_m = 0.0, p50_m = 0.0, p90_m = 0.0, p95_m = 0.0, p99_m = 0.0, max_m = 0.0;
  double mean_m = 0.0;
};
DistanceSummary summarise_distances(std::span<const double> distances_m);

// Coverage of trajectories by a speed-dependent set, each trajectory against the set
// materialised at its own speed (dynamic_set.hpp's rule, bit for bit as materialise).
struct StateCoverage {
  // Per trajectory: its nearest element of the set at its speed (index into that
  // materialised set: profiles first, then the fixed part) and the distance to it; ties
  // go to the lowest index, as nearest_elements on the materialised set.
  Nearest nearest;
  std::vector<double> covered;  // per epsilon: coverage_at(nearest, epsilons_m)
  // Elements per agent: the size of the set materialised at each agent's speed (every
  // DynamicSet today materialises size() elements at any speed).
  double mean_elements = 0.0;
  std::size_t max_elements = 0;
  DistanceSummary distance;     // of nearest.distance_m
  double seconds = 0.0;
};

// `speeds_mps` holds one present speed per trajectory (STATES.npy column 0, see
// speeds_from_states). Fast: trajectories are taken in speed order and the profiles
// materialised for a batch of them at once (DynamicSet::materialise_many: each profile
// integrated once per speed knot the batch needs), the fixed part is searched in place,
// and the search stops each pair early (trajectory_distance_bounded), in parallel.
// Throws InputError for an empty set, a speed count or horizon that disagrees with the
// trajectories, a negative or non-finite speed ("speeds: trajectory i ..."), a
// non-finite trajectory ("trajectories: trajectory i, point t ..."), and whatever
// materialise throws for the set.
StateCoverage coverage_of_dynamic_set(const DynamicSet& set, const TrajectorySet& trajectories,
                                      std::span<const float> speeds_mps,
                                      const std::vector<double>& epsilons_m,
                                      Metric metric = Metric::kMax, bool show_progress = true);

struct CurvePoint {
  double epsilon_m;
  std::size_t set_size;
  double seconds;
};

// The set-size-versus-epsilon curve of fixed sets: the deterministic greedy cover of
// `candidates` at each epsilon (100% coverage of the candidates by construction).
std::vector<CurvePoint> fixed_cover_curve(const TrajectorySet& candidates,
                                          const std::vector<double>& epsilons_m,
                                          bool show_progress = true);

}  // namespace covernet::trajset
