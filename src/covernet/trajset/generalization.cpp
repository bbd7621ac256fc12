#include "covernet/trajset/generalization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>

#include "covernet/core/error.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/hybrid_set.hpp"
#include "covernet/trajset/refine_to_means.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"

namespace covernet::trajset {

namespace {

const std::vector<std::string> kFamilies = {"fixed",       "dynamic",    "hybrid", "hybrid_profiles_first",
                                            "speed_fixed", "speed_hybrid"};
constexpr const char* kFamilyList = "fixed, dynamic, hybrid, hybrid_profiles_first, speed_fixed, speed_hybrid";

std::string check_distances(const std::vector<double>& values, const char* field) {
  if (values.empty()) return std::string(field) + " = []: must hold at least one distance";
  for (double v : values) {
    if (!(v > 0.0) || !std::isfinite(v)) return detail::invalid_field(field, v, "every distance must be > 0");
  }
  return "";
}

// Futures with their speeds.
struct Futures {
  const TrajectorySet& futures;
  std::span<const float> speeds;
};

// One family at one epsilon, built from `build` (the train futures, perhaps augmented):
// the set, its size and its distances to the test futures and to the train futures as
// recorded.
GeneralizationRow build_and_measure(const std::string& family, double eps, Futures build, Futures recorded,
                                    Futures held_out, const std::vector<ControlProfile>& profiles,
                                    const GeneralizationOptions& options) {
  GeneralizationRow row;
  row.family = family;
  row.build_epsilon_m = eps;
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> test_nearest, train_nearest;
  if (family == "fixed") {
    FixedCoverOptions fo;
    fo.epsilon_m = eps;
    fo.min_gain = options.min_gain;
    fo.show_progress = false;
    TrajectorySet set = build.futures.subset(greedy_cover(build.futures, fo).chosen);
    if (options.refine_iterations > 0 && !set.empty()) {
      set = refine_to_means(set, build.futures, eps, options.refine_iterations);
    }
    row.build_seconds = detail::seconds_since(start);
    row.elements = set.size();
    row.mean_elements = static_cast<double>(row.elements);
    if (!set.empty()) {  // min_gain may leave nothing
      test_nearest = nearest_elements(set, held_out.futures, Metric::kMax, false).distance_m;
      train_nearest = nearest_elements(set, recorded.futures, Metric::kMax, false).distance_m;
      if (options.narrow) {
        DynamicSet one;
        one.hybrid = true;  // a fixed part only
        one.model.bicycle.horizon = set.horizon();
        one.fixed = set;
        row.narrowed = options.narrow(SpeedConditionedSet::from_dynamic_set(std::move(one)));
      }
    }
  } else if (family == "speed_fixed" || family == "speed_hybrid") {
    SpeedConditionedOptions so = options.speed;
    so.family = family == "speed_fixed" ? BinFamily::kFixed : BinFamily::kHybrid;
    so.epsilon_m = eps;
    so.min_gain = family == "speed_fixed" ? options.min_gain : 1;
    so.refine_iterations = family == "speed_fixed" ? options.refine_iterations : 0;
    so.hybrid.dynamic.model = options.model;
    so.show_progress = false;
    const SpeedConditionedSet set = build_speed_conditioned_set(build.futures, build.speeds, profiles, so);
    row.build_seconds = detail::seconds_since(start);
    const StateCoverage test_cov = coverage_of_speed_conditioned_set(set, held_out.futures, held_out.speeds,
                                                                     options.at_m, Metric::kMax, false);
    test_nearest = test_cov.nearest.distance_m;
    row.mean_elements = test_cov.mean_elements;
    row.elements = test_cov.max_elements;
    row.bins = set.bins.size();
    for (const DynamicSet& b : set.bins) row.elements_dynamic = std::max(row.elements_dynamic, b.profiles.size());
    train_nearest = coverage_of_speed_conditioned_set(set, recorded.futures, recorded.speeds, {eps}, Metric::kMax,
                                                      false)
                        .nearest.distance_m;
    if (options.narrow) row.narrowed = options.narrow(set);
  } else {
    DynamicCoverOptions dyn;
    dyn.epsilon_m = eps;
    dyn.model = options.model;
    dyn.model.bicycle.horizon = build.futures.horizon();
    dyn.show_progress = false;
    DynamicSet set;
    if (family == "dynamic") {
      set = make_dynamic_set(profiles, prune_profiles(build.futures, build.speeds, profiles, dyn), dyn);
    } else {
      HybridSetOptions ho;
      ho.dynamic = dyn;
      ho.order = family == "hybrid" ? HybridOrder::kJoint : HybridOrder::kProfilesFirst;
      set = build_hybrid_set(build.futures, build.speeds, profiles, ho).set;
    }
    row.build_seconds = detail::seconds_since(start);
    row.elements = set.size();
    row.mean_elements = static_cast<double>(row.elements);
    row.elements_dynamic = set.profiles.size();
    test_nearest = nearest_in_dynamic_set(set, held_out.futures, held_out.speeds);
    train_nearest = nearest_in_dynamic_set(set, recorded.futures, recorded.speeds);
    if (options.narrow && set.size() > 0) row.narrowed = options.narrow(SpeedConditionedSet::from_dynamic_set(set));
  }
  // An empty set covers nothing (the distances stay empty: coverage 0).
  test_nearest.resize(held_out.futures.size(), std::numeric_limits<double>::infinity());
  train_nearest.resize(recorded.futures.size(), std::numeric_limits<double>::infinity());
  row.coverage = coverage_at(test_nearest, options.at_m);
  row.train_coverage = coverage_at(train_nearest, {eps}).front();
  return row;
}

// CandidateCeiling of the test futures against `build` (header).
CandidateCeiling candidate_ceiling(Futures build, Futures held_out, const GeneralizationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  CandidateCeiling c;
  c.all = coverage_at(nearest_elements(build.futures, held_out.futures, Metric::kMax, options.show_progress),
                      options.at_m);
  const std::vector<double> edges = speed_bin_edges(build.speeds, options.speed);
  c.speed_bins = edges.size() + 1;
  std::vector<std::vector<std::size_t>> tests_of_bin(c.speed_bins);
  for (std::size_t i = 0; i < held_out.speeds.size(); ++i) tests_of_bin[bin_of_speed(edges, held_out.speeds[i])].push_back(i);
  // A test future whose bin has no candidates stays uncovered (infinity).
  std::vector<double> nearest(held_out.futures.size(), std::numeric_limits<double>::infinity());
  for (std::size_t b = 0; b < c.speed_bins; ++b) {
    const std::vector<std::size_t> members = bin_members(edges, options.speed.overlap_mps, build.speeds, b);
    if (tests_of_bin[b].empty() || members.empty()) continue;
    const Nearest n = nearest_elements(build.futures.subset(members), held_out.futures.subset(tests_of_bin[b]),
                                       Metric::kMax, false);
    for (std::size_t j = 0; j < tests_of_bin[b].size(); ++j) nearest[tests_of_bin[b][j]] = n.distance_m[j];
  }
  c.speed_bin = coverage_at(nearest, options.at_m);
  c.seconds = detail::seconds_since(start);
  return c;
}

}  // namespace

std::string GeneralizationOptions::validate() const {
  if (std::string p = check_distances(build_epsilons_m, "build_epsilons_m"); !p.empty()) return p;
  if (std::string p = check_distances(at_m, "at_m"); !p.empty()) return p;
  if (families.empty()) return std::string("families = []: must name at least one of ") + kFamilyList;
  for (const std::string& f : families) {
    if (std::find(kFamilies.begin(), kFamilies.end(), f) == kFamilies.end()) {
      return "families: '" + f + "' is not one of " + kFamilyList;
    }
  }
  if (std::string p = speed.validate(); !p.empty()) return "speed." + p;
  if (min_gain == 0) return detail::invalid_field("min_gain", min_gain, "must be >= 1");
  if (refine_iterations > 100) return detail::invalid_field("refine_iterations", refine_iterations, "must be <= 100");
  if (std::string p = augment.validate(); !p.empty()) return "augment." + p;
  return model.validate();
}

GeneralizationReport held_out_coverage(const TrajectorySet& train, std::span<const float> train_speeds_mps,
                                       const TrajectorySet& test, std::span<const float> test_speeds_mps,
                                       const std::vector<ControlProfile>& profiles,
                                       const GeneralizationOptions& options) {
  detail::throw_if_invalid("GeneralizationOptions", options.validate());
  if (train.empty() || test.empty()) throw InputError("held_out_coverage: the train and test futures must not be empty");
  if (train.horizon() != test.horizon()) {
    throw InputError("held_out_coverage: train futures have " + std::to_string(train.horizon()) +
                     " points, test futures " + std::to_string(test.horizon()));
  }
  if (train_speeds_mps.size() != train.size() || test_speeds_mps.size() != test.size()) {
    throw InputError("held_out_coverage: one speed per future is needed (train " + std::to_string(train.size()) +
                     " futures, " + std::to_string(train_speeds_mps.size()) + " speeds; test " +
                     std::to_string(test.size()) + " futures, " + std::to_string(test_speeds_mps.size()) + " speeds)");
  }
  train.check_finite("train futures");
  test.check_finite("test futures");
  // The futures the sets are built from: the train futures, augmented (only the speed
  // enters any family).
  AugmentedSpeeds augmented = augment_with_speeds(train, train_speeds_mps, options.augment);
  TrajectorySet build_from = std::move(augmented.futures);
  std::vector<float> build_speeds = std::move(augmented.speeds_mps);
  GeneralizationReport report;
  report.n_train = train.size();
  report.n_built_from = build_from.size();
  report.n_test = test.size();
  report.n_profiles_grid = profiles.size();
  report.at_m = options.at_m;
  std::vector<double> epsilons = options.build_epsilons_m;
  std::sort(epsilons.begin(), epsilons.end());
  for (const std::string& family : options.families) {
    for (double eps : epsilons) {
      report.rows.push_back(
          build_and_measure(family, eps, {build_from, build_speeds}, {train, train_speeds_mps},
                            {test, test_speeds_mps}, profiles, options));
      if (options.show_progress) {
        const GeneralizationRow& r = report.rows.back();
        std::cerr << "generalization: " << family << " at " << eps << " m: " << r.mean_elements
                  << " elements per agent (at most " << r.elements << "), held-out";
        for (std::size_t i = 0; i < options.at_m.size(); ++i) {
          std::cerr << " " << options.at_m[i] << " m " << r.coverage[i];
        }
        std::cerr << " (" << r.build_seconds << " s)\n";
      }
    }
  }
  if (options.candidate_ceiling) {
    report.ceiling = candidate_ceiling({build_from, build_speeds}, {test, test_speeds_mps}, options);
    if (options.show_progress) {
      std::cerr << "generalization: candidate ceiling (" << build_from.size() << " candidates), held-out";
      for (std::size_t i = 0; i < options.at_m.size(); ++i) {
        std::cerr << " " << options.at_m[i] << " m " << report.ceiling->all[i] << " (speed bins "
                  << report.ceiling->speed_bin[i] << ")";
      }
      std::cerr << " (" << report.ceiling->seconds << " s)\n";
    }
  }
  return report;
}

}  // namespace covernet::trajset
