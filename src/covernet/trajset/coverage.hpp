#pragma once
// How well a trajectory set covers held-out trajectories: for each trajectory, the
// distance to its nearest set element under a metric; coverage at epsilon is the
// fraction whose nearest element is within epsilon (float32 comparison, as the cover).

#include <cstddef>
#include <span>
#include <vector>

#include "covernet/trajset/distance.hpp"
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
