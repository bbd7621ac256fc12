#include "covernet/trajset/hybrid_set.hpp"

#include <chrono>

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

HybridSetResult build_hybrid_set(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                 const std::vector<ControlProfile>& profiles,
                                 const HybridSetOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  HybridSetResult result;
  result.dynamic = prune_profiles(candidates, speeds_mps, profiles, options.dynamic);
  result.set = make_dynamic_set(profiles, result.dynamic, options.dynamic);
  result.set.hybrid = true;
  FixedPart part = cover_leftovers(candidates, result.dynamic.covered, options);
  result.set.fixed = std::move(part.set);
  result.fixed_from = std::move(part.from);
  result.fixed_seconds = part.seconds;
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
    curve.push_back(point);
  }
  return curve;
}

}  // namespace covernet::trajset
