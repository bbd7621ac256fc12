#pragma once
// Hybrid sets and the coverage curve of paper Fig. 5.
// A hybrid set is a pruned dynamic set (profiles chosen by greedy cover of the
// candidates, each candidate tested from its own speed) plus a fixed greedy cover of the
// candidates that no chosen profile covers: it covers 100% of the candidates at its
// epsilon by construction. The curve compares, per epsilon, the size of the fixed set
// covering all candidates with the size of the hybrid one.

#include <cstddef>
#include <span>
#include <vector>

#include "covernet/trajset/dynamic_set.hpp"

namespace covernet::trajset {

struct HybridSetOptions {
  DynamicCoverOptions dynamic;  // epsilon, stopping rule, model
  // The fixed part picks only uncovered leftovers (fixed_cover.hpp's uncovered_only).
  bool fixed_uncovered_only = false;

  std::string validate() const { return dynamic.validate(); }
};

struct HybridSetResult {
  DynamicSet set;                  // profiles + fixed part
  DynamicCoverResult dynamic;      // the profile cover (coverage of the dynamic part alone)
  std::vector<std::size_t> fixed_from;  // candidate index of each fixed element
  double fixed_seconds = 0.0;
  double seconds = 0.0;
};

// The dynamic set of a profile cover: the chosen profiles, in pick order.
DynamicSet make_dynamic_set(const std::vector<ControlProfile>& profiles,
                            const DynamicCoverResult& cover, const DynamicCoverOptions& options);

// Throws as prune_profiles.
HybridSetResult build_hybrid_set(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                 const std::vector<ControlProfile>& profiles,
                                 const HybridSetOptions& options);

struct HybridCurvePoint {
  double epsilon_m = 0.0;
  std::size_t fixed_size = 0;       // fixed greedy cover of all candidates
  std::size_t hybrid_size = 0;      // hybrid_dynamic + hybrid_fixed
  std::size_t hybrid_dynamic = 0;   // profiles chosen
  std::size_t hybrid_fixed = 0;     // fixed trajectories for the rest
  double dynamic_coverage = 0.0;    // fraction of candidates the profiles alone cover
  double fixed_seconds = 0.0;
  double hybrid_seconds = 0.0;      // relation + greedy + fixed part (table shared)
};

// The curve at each epsilon. The profile table is built once and shared by all epsilons.
// `options.dynamic.epsilon_m` is ignored (each epsilon of the list is used).
std::vector<HybridCurvePoint> hybrid_cover_curve(const TrajectorySet& candidates,
                                                 std::span<const float> speeds_mps,
                                                 const std::vector<ControlProfile>& profiles,
                                                 const std::vector<double>& epsilons_m,
                                                 const HybridSetOptions& options);

}  // namespace covernet::trajset
