// Hybrid sets reach 100% coverage of their candidates at their epsilon; the curve is
// consistent with the fixed cover and with the hybrid builder.

#include "covernet/trajset/hybrid_set.hpp"

#include <gtest/gtest.h>

#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/distance.hpp"
#include "dynamic_test_sets.hpp"
#include "covernet/trajset/fixed_cover.hpp"

namespace covernet::trajset {
namespace {

using Sampled = testing::SampledWithSpeeds;
Sampled sampled(std::size_t n, std::uint64_t seed) { return testing::sampled_with_speeds(n, seed); }
using testing::small_grid;

// The paper's order (profiles first) unless `order` says otherwise.
HybridSetOptions options_at(double eps, HybridOrder order = HybridOrder::kProfilesFirst) {
  HybridSetOptions options;
  options.dynamic.epsilon_m = eps;
  options.dynamic.show_progress = false;
  options.order = order;
  return options;
}

TEST(HybridSet, CoversAllCandidatesAtItsEpsilon) {
  const Sampled c = sampled(1200, 21);
  for (double eps : {1.0, 3.0}) {
    const HybridSetResult h = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(eps));
    EXPECT_TRUE(h.set.hybrid);
    EXPECT_EQ(h.set.profiles.size(), h.dynamic.chosen.size());
    EXPECT_GT(h.set.fixed.size(), 0u);
    EXPECT_EQ(h.set.fixed.size(), h.fixed_from.size());
    // The fixed elements are candidates the profiles left uncovered.
    for (std::size_t j = 0; j < h.fixed_from.size(); ++j) {
      EXPECT_EQ(h.dynamic.covered[h.fixed_from[j]], 0);
      EXPECT_EQ(trajectory_distance(h.set.fixed.trajectory(j), c.futures.trajectory(h.fixed_from[j]), Metric::kMax), 0.0);
    }
    const std::vector<double> nearest = nearest_in_dynamic_set(h.set, c.futures, c.speeds);
    std::size_t covered = 0;
    for (double d : nearest) covered += within(d, eps);
    EXPECT_EQ(covered, c.futures.size()) << "epsilon " << eps;
  }
}

TEST(HybridSet, Deterministic) {
  const Sampled c = sampled(600, 4);
  const HybridSetResult a = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(2.0));
  const HybridSetResult b = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(2.0));
  EXPECT_EQ(a.dynamic.chosen, b.dynamic.chosen);
  EXPECT_EQ(a.fixed_from, b.fixed_from);
}

TEST(HybridSet, CurveAgreesWithTheBuildersAndIsSmallerThanFixed) {
  const Sampled c = sampled(1500, 8);
  const std::vector<double> eps = {2.0, 4.0};
  const auto curve = hybrid_cover_curve(c.futures, c.speeds, small_grid(), eps, options_at(1.0));
  ASSERT_EQ(curve.size(), 2u);
  for (std::size_t e = 0; e < eps.size(); ++e) {
    FixedCoverOptions fixed;
    fixed.epsilon_m = eps[e];
    fixed.show_progress = false;
    EXPECT_EQ(curve[e].fixed_size, greedy_cover(c.futures, fixed).chosen.size());
    const HybridSetResult h = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(eps[e]));
    EXPECT_EQ(curve[e].hybrid_dynamic, h.set.profiles.size());
    EXPECT_EQ(curve[e].hybrid_fixed, h.set.fixed.size());
    EXPECT_EQ(curve[e].hybrid_size, h.set.size());
    EXPECT_DOUBLE_EQ(curve[e].dynamic_coverage, static_cast<double>(h.dynamic.n_covered) / 1500.0);
    // The paper's Fig. 5 claim, on these candidates: hybrid needs fewer elements.
    EXPECT_LT(curve[e].hybrid_size, curve[e].fixed_size) << "epsilon " << eps[e];
  }
  EXPECT_GT(curve[0].hybrid_size, curve[1].hybrid_size);
}

TEST(HybridSet, TheJointHybridCoversEverythingAndIsNeverLarger) {
  const Sampled c = sampled(1500, 8);
  for (double eps : {1.0, 2.0, 4.0}) {
    const HybridSetResult joint = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(eps, HybridOrder::kJoint));
    const HybridSetResult paper = build_hybrid_set(c.futures, c.speeds, small_grid(), options_at(eps));
    FixedCoverOptions fixed;
    fixed.epsilon_m = eps;
    fixed.show_progress = false;
    const std::size_t fixed_size = greedy_cover(c.futures, fixed).chosen.size();
    EXPECT_LE(joint.set.size(), paper.set.size()) << "epsilon " << eps;
    EXPECT_LE(joint.set.size(), fixed_size) << "epsilon " << eps;
    EXPECT_TRUE(joint.built_by == "joint" || joint.built_by == "profiles-first" || joint.built_by == "fixed");
    // Measured again, independently of the builder: every candidate within epsilon of the
    // set materialised at its own speed.
    const std::vector<double> nearest = nearest_in_dynamic_set(joint.set, c.futures, c.speeds);
    std::size_t covered = 0;
    for (double d : nearest) covered += within(d, eps);
    EXPECT_EQ(covered, c.futures.size()) << "epsilon " << eps;
    EXPECT_EQ(joint.set.fixed.size(), joint.fixed_from.size());
  }
}

TEST(HybridSet, TheRawJointGreedyCoversEverythingAndMatchesTheCurve) {
  const Sampled c = sampled(1200, 21);
  const std::vector<double> eps = {2.0, 3.0};
  const auto curve = hybrid_cover_curve(c.futures, c.speeds, small_grid(), eps, options_at(1.0));
  for (std::size_t e = 0; e < eps.size(); ++e) {
    HybridSetOptions o = options_at(eps[e], HybridOrder::kJoint);
    o.never_larger = false;
    const HybridSetResult joint = build_hybrid_set(c.futures, c.speeds, small_grid(), o);
    EXPECT_EQ(joint.built_by, "joint");
    EXPECT_EQ(curve[e].joint_size, joint.set.size());
    EXPECT_EQ(curve[e].joint_dynamic, joint.set.profiles.size());
    EXPECT_EQ(curve[e].joint_fixed, joint.set.fixed.size());
    const std::vector<double> nearest = nearest_in_dynamic_set(joint.set, c.futures, c.speeds);
    std::size_t covered = 0;
    for (double d : nearest) covered += within(d, eps[e]);
    EXPECT_EQ(covered, c.futures.size()) << "epsilon " << eps[e];
  }
}

TEST(HybridOrder, NamesReadBack) {
  EXPECT_EQ(parse_hybrid_order("joint"), HybridOrder::kJoint);
  EXPECT_EQ(parse_hybrid_order("profiles-first"), HybridOrder::kProfilesFirst);
  EXPECT_FALSE(parse_hybrid_order("paper").has_value());
  EXPECT_EQ(hybrid_order_name(HybridOrder::kJoint), "joint");
  EXPECT_EQ(hybrid_order_name(HybridOrder::kProfilesFirst), "profiles-first");
}

}  // namespace
}  // namespace covernet::trajset
