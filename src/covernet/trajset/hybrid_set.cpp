#include "covernet/trajset/hybrid_set.hpp"

#include <chrono>
#include <cmath>
#include <string>

#include "covernet/core/error.hpp"
#include "covernet/trajset/detail/joint_cover.hpp"
#include "covernet/trajset/detail/neighbor_index.hpp"
#include "covernet/trajset/detail/profile_cover.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/fixed_cover.hpp"

namespace covernet::trajset {

namespace {

using detail::seconds_since;

struct FixedPart {
  TrajectorySet set;
  std::vector<std::size_t> from;  // candidate indices
  double seconds = 0.0;
};

// Fixed greedy cover of the candidates the profiles leave uncovered.
FixedPart cover_leftovers(const TrajectorySet& candidates, const std::vector<std::uint8_t>& covered,
                          const HybridSetOptions& options) {
  std::vector<std::size_t> left;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!covered[i]) left.push_back(i);
  }
  FixedPart part;
  part.set = TrajectorySet(0, candidates.horizon(), {});
  if (left.empty()) return part;
  const TrajectorySet leftovers = candidates.subset(left);
  FixedCoverOptions fixed;
  fixed.epsilon_m = options.dynamic.epsilon_m;
  fixed.uncovered_only = options.fixed_uncovered_only;
  fixed.show_progress = options.dynamic.show_progress;
  const FixedCoverResult result = greedy_cover(leftovers, fixed);
  part.seconds = result.seconds;
  for (std::size_t j : result.chosen) part.from.push_back(left[j]);
  part.set = candidates.subset(part.from);
  return part;
}

}  // namespace

DynamicSet make_dynamic_set(const std::vector<ControlProfile>& profiles,
                            const DynamicCoverResult& cover, const DynamicCoverOptions& options) {
  DynamicSet set;
  set.model = options.model;
  set.epsilon_m = options.epsilon_m;
  set.hybrid = false;
  set.fixed = TrajectorySet(0, options.model.bicycle.horizon, {});
  for (std::size_t p : cover.chosen) set.profiles.push_back(profiles.at(p));
  return set;
}

namespace {

// The paper's order from a profile cover: its profiles, then a fixed cover of the rest.
HybridSetResult profiles_first_from(const TrajectorySet& candidates, DynamicCoverResult cover,
                                    const std::vector<ControlProfile>& profiles, const HybridSetOptions& options) {
  HybridSetResult result;
  result.built_by = "profiles-first";
  result.dynamic = std::move(cover);
  result.set = make_dynamic_set(profiles, result.dynamic, options.dynamic);
  result.set.hybrid = true;
  FixedPart part = cover_leftovers(candidates, result.dynamic.covered, options);
  result.set.fixed = std::move(part.set);
  result.fixed_from = std::move(part.from);
  result.fixed_seconds = part.seconds;
  return result;
}

// The joint greedy over the relation and the candidates' own neighbourhoods.
HybridSetResult joint_hybrid(const TrajectorySet& candidates, const detail::CoverRelation& relation,
                             const std::vector<ControlProfile>& profiles, const HybridSetOptions& options) {
  const detail::NeighborIndex index(candidates, options.dynamic.epsilon_m);
  detail::JointCoverResult joint = detail::joint_greedy_cover(relation, index, options.dynamic);
  if (options.drop_redundant) detail::drop_redundant_picks(relation, index, joint);
  HybridSetResult result;
  result.built_by = "joint";
  result.dynamic.chosen = joint.profiles;
  result.dynamic.covered = joint.covered_by_profiles;
  result.dynamic.n_candidates = candidates.size();
  result.dynamic.n_profiles = profiles.size();
  for (std::uint8_t c : joint.covered_by_profiles) result.dynamic.n_covered += c;
  result.dynamic.pairs = relation.candidates.size();
  result.dynamic.relation_seconds = relation.seconds;
  result.dynamic.greedy_seconds = joint.seconds;
  result.set = make_dynamic_set(profiles, result.dynamic, options.dynamic);
  result.set.hybrid = true;
  result.fixed_from = joint.fixed;
  result.set.fixed = candidates.empty() ? TrajectorySet(0, options.dynamic.model.bicycle.horizon, {})
                                        : candidates.subset(joint.fixed);
  return result;
}

// The fixed greedy cover as a hybrid set with no profiles.
HybridSetResult fixed_only(const TrajectorySet& candidates, const std::vector<ControlProfile>& profiles,
                           const HybridSetOptions& options) {
  FixedCoverOptions fixed;
  fixed.epsilon_m = options.dynamic.epsilon_m;
  fixed.show_progress = options.dynamic.show_progress;
  const FixedCoverResult cover = greedy_cover(candidates, fixed);
  HybridSetResult result;
  result.built_by = "fixed";
  result.dynamic.covered.assign(candidates.size(), 0);
  result.dynamic.n_candidates = candidates.size();
  result.dynamic.n_profiles = profiles.size();
  result.set = make_dynamic_set(profiles, result.dynamic, options.dynamic);
  result.set.hybrid = true;
  result.fixed_from = cover.chosen;
  result.set.fixed = candidates.subset(cover.chosen);
  result.fixed_seconds = cover.seconds;
  return result;
}

}  // namespace

std::optional<HybridOrder> parse_hybrid_order(std::string_view text) {
  if (text == "joint") return HybridOrder::kJoint;
  if (text == "profiles-first") return HybridOrder::kProfilesFirst;
  return std::nullopt;
}

std::string_view hybrid_order_name(HybridOrder order) {
  return order == HybridOrder::kJoint ? "joint" : "profiles-first";
}

HybridSetResult build_hybrid_set(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                 const std::vector<ControlProfile>& profiles,
                                 const HybridSetOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.order == HybridOrder::kProfilesFirst) {
    HybridSetResult result = profiles_first_from(candidates, prune_profiles(candidates, speeds_mps, profiles, options.dynamic),
                                                 profiles, options);
    result.seconds = seconds_since(start);
    return result;
  }
  detail::throw_if_invalid("HybridSetOptions", options.validate());
  candidates.check_finite("candidates");
  detail::check_speeds(speeds_mps, "candidate");
  const detail::ProfileTable table(options.dynamic.model, profiles, speeds_mps);
  const detail::CoverRelation relation = detail::profile_cover_relation(
      table, candidates, speeds_mps, options.dynamic.epsilon_m, options.dynamic.show_progress);
  HybridSetResult result = joint_hybrid(candidates, relation, profiles, options);
  result.dynamic.table_seconds = table.seconds();
  if (options.never_larger) {
    for (HybridSetResult other :
         {profiles_first_from(candidates, detail::greedy_profile_cover(relation, options.dynamic), profiles, options),
          fixed_only(candidates, profiles, options)}) {
      if (other.set.size() < result.set.size()) result = std::move(other);
    }
  }
  result.seconds = seconds_since(start);
  return result;
}

std::vector<HybridCurvePoint> hybrid_cover_curve(const TrajectorySet& candidates,
                                                 std::span<const float> speeds_mps,
                                                 const std::vector<ControlProfile>& profiles,
                                                 const std::vector<double>& epsilons_m,
                                                 const HybridSetOptions& options) {
  candidates.check_finite("candidates");
  HybridSetOptions at = options;
  // Validates speeds and the model once (epsilon of each point checked below).
  for (double eps : epsilons_m) {
    at.dynamic.epsilon_m = eps;
    detail::throw_if_invalid("HybridSetOptions", at.validate());
  }
  const detail::ProfileTable table(options.dynamic.model, profiles, speeds_mps);
  std::vector<HybridCurvePoint> curve;
  for (double eps : epsilons_m) {
    at.dynamic.epsilon_m = eps;
    HybridCurvePoint point;
    point.epsilon_m = eps;

    FixedCoverOptions fixed;
    fixed.epsilon_m = eps;
    fixed.show_progress = options.dynamic.show_progress;
    const FixedCoverResult all_fixed = greedy_cover(candidates, fixed);
    point.fixed_size = all_fixed.chosen.size();
    point.fixed_seconds = all_fixed.seconds;

    const auto hybrid_start = std::chrono::steady_clock::now();
    const detail::CoverRelation relation =
        detail::profile_cover_relation(table, candidates, speeds_mps, eps, options.dynamic.show_progress);
    const DynamicCoverResult cover = detail::greedy_profile_cover(relation, at.dynamic);
    const FixedPart part = cover_leftovers(candidates, cover.covered, at);
    point.hybrid_dynamic = cover.chosen.size();
    point.hybrid_fixed = part.set.size();
    point.hybrid_size = point.hybrid_dynamic + point.hybrid_fixed;
    point.dynamic_coverage = candidates.empty() ? 0.0
                                                : static_cast<double>(cover.n_covered) /
                                                      static_cast<double>(candidates.size());
    point.hybrid_seconds = seconds_since(hybrid_start);

    const auto joint_start = std::chrono::steady_clock::now();
    const detail::NeighborIndex index(candidates, eps);
    detail::JointCoverResult joint = detail::joint_greedy_cover(relation, index, at.dynamic);
    if (options.drop_redundant) detail::drop_redundant_picks(relation, index, joint);
    point.joint_dropped = joint.dropped;
    point.joint_dynamic = joint.profiles.size();
    point.joint_fixed = joint.fixed.size();
    point.joint_size = point.joint_dynamic + point.joint_fixed;
    point.joint_seconds = seconds_since(joint_start);
    curve.push_back(point);
  }
  return curve;
}

}  // namespace covernet::trajset
