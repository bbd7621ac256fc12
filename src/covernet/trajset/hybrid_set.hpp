#pragma once
// Hybrid sets and the coverage curve of paper Fig. 5.
// A hybrid set is control profiles (each candidate tested from its own speed) plus fixed
// trajectories; it covers 100% of the candidates at its epsilon by construction. Two
// ways to pick them (HybridOrder):
//   - kJoint (the default): one greedy over both kinds, each pick whichever profile or
//     fixed element covers the most uncovered candidates (detail/joint_cover.hpp), then a
//     reverse delete that drops the picks later picks made redundant (drop_redundant);
//   - kProfilesFirst (the paper's §3.3 order): the greedy over profiles, then a fixed
//     greedy cover of the candidates no chosen profile covers.
// With never_larger (the default), build_hybrid_set also builds the profiles-first hybrid
// and the fixed cover and returns the smallest of the three (the joint one on ties): a
// greedy over more choices is usually, but not provably, smaller.
// The curve compares, per epsilon, the size of the fixed set covering all candidates with
// the size of both hybrids.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/trajset/dynamic_set.hpp"

namespace covernet::trajset {

enum class HybridOrder { kJoint, kProfilesFirst };
std::optional<HybridOrder> parse_hybrid_order(std::string_view text);  // "joint" | "profiles-first"
std::string_view hybrid_order_name(HybridOrder order);

struct HybridSetOptions {
  DynamicCoverOptions dynamic;  // epsilon, stopping rule, model
  HybridOrder order = HybridOrder::kJoint;
  // kJoint: return the smallest of the joint hybrid, the profiles-first hybrid and the
  // fixed cover (more work: three covers).
  bool never_larger = true;
  // kJoint: after the greedy, drop every pick that the picks kept cover between them
  // (detail/joint_cover.hpp's drop_redundant_picks, a reverse delete).
  bool drop_redundant = true;
  // kProfilesFirst: the fixed part picks only uncovered leftovers (fixed_cover.hpp's
  // uncovered_only).
  bool fixed_uncovered_only = false;

  std::string validate() const { return dynamic.validate(); }
};

struct HybridSetResult {
  DynamicSet set;                  // profiles + fixed part
  // Which cover `set` is: "joint", "profiles-first" or "fixed" (never_larger's choice).
  std::string built_by;
  DynamicCoverResult dynamic;      // the profiles chosen, and what they alone cover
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
  // The profiles-first hybrid (the paper's order).
  std::size_t hybrid_size = 0;      // hybrid_dynamic + hybrid_fixed
  std::size_t hybrid_dynamic = 0;   // profiles chosen
  std::size_t hybrid_fixed = 0;     // fixed trajectories for the rest
  double dynamic_coverage = 0.0;    // fraction of candidates the profiles alone cover
  // The joint hybrid (after drop_redundant where set, without never_larger's choice).
  std::size_t joint_size = 0, joint_dynamic = 0, joint_fixed = 0;
  std::size_t joint_dropped = 0;    // redundant picks drop_redundant removed (in no size above)
  double joint_seconds = 0.0;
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
