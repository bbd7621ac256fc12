#include "covernet/trajset/generalization.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "covernet/core/error.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/hybrid_set.hpp"

namespace covernet::trajset {

namespace {

const std::vector<std::string> kFamilies = {"fixed", "dynamic", "hybrid", "hybrid_profiles_first"};

std::string check_distances(const std::vector<double>& values, const char* field) {
  if (values.empty()) return std::string(field) + " = []: must hold at least one distance";
  for (double v : values) {
    if (!(v > 0.0) || !std::isfinite(v)) return detail::invalid_field(field, v, "every distance must be > 0");
  }
  return "";
}

// One family at one epsilon: the set, its size and its distances to the test futures.
GeneralizationRow build_and_measure(const std::string& family, double eps, const TrajectorySet& train,
                                    std::span<const float> train_speeds, const TrajectorySet& test,
                                    std::span<const float> test_speeds, const std::vector<ControlProfile>& profiles,
                                    const GeneralizationOptions& options) {
  GeneralizationRow row;
  row.family = family;
  row.build_epsilon_m = eps;
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> test_nearest, train_nearest;
  if (family == "fixed") {
    FixedCoverOptions fo;
    fo.epsilon_m = eps;
    fo.show_progress = false;
    const TrajectorySet set = train.subset(greedy_cover(train, fo).chosen);
    row.build_seconds = detail::seconds_since(start);
    row.elements = set.size();
    test_nearest = nearest_elements(set, test, Metric::kMax, false).distance_m;
    train_nearest = nearest_elements(set, train, Metric::kMax, false).distance_m;
  } else {
    DynamicCoverOptions dyn;
    dyn.epsilon_m = eps;
    dyn.model = options.model;
    dyn.model.bicycle.horizon = train.horizon();
    dyn.show_progress = false;
    DynamicSet set;
    if (family == "dynamic") {
      set = make_dynamic_set(profiles, prune_profiles(train, train_speeds, profiles, dyn), dyn);
    } else {
      HybridSetOptions ho;
      ho.dynamic = dyn;
      ho.order = family == "hybrid" ? HybridOrder::kJoint : HybridOrder::kProfilesFirst;
      set = build_hybrid_set(train, train_speeds, profiles, ho).set;
    }
    row.build_seconds = detail::seconds_since(start);
    row.elements = set.size();
    row.elements_dynamic = set.profiles.size();
    test_nearest = nearest_in_dynamic_set(set, test, test_speeds);
    train_nearest = nearest_in_dynamic_set(set, train, train_speeds);
  }
  row.coverage = coverage_at(test_nearest, options.at_m);
  row.train_coverage = coverage_at(train_nearest, {eps}).front();
  return row;
}

}  // namespace

std::string GeneralizationOptions::validate() const {
  if (std::string p = check_distances(build_epsilons_m, "build_epsilons_m"); !p.empty()) return p;
  if (std::string p = check_distances(at_m, "at_m"); !p.empty()) return p;
  if (families.empty()) return "families = []: must name at least one of fixed, dynamic, hybrid, hybrid_profiles_first";
  for (const std::string& f : families) {
    if (std::find(kFamilies.begin(), kFamilies.end(), f) == kFamilies.end()) {
      return "families: '" + f + "' is not one of fixed, dynamic, hybrid, hybrid_profiles_first";
    }
  }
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
  GeneralizationReport report;
  report.n_train = train.size();
  report.n_test = test.size();
  report.n_profiles_grid = profiles.size();
  report.at_m = options.at_m;
  std::vector<double> epsilons = options.build_epsilons_m;
  std::sort(epsilons.begin(), epsilons.end());
  for (const std::string& family : options.families) {
    for (double eps : epsilons) {
      report.rows.push_back(
          build_and_measure(family, eps, train, train_speeds_mps, test, test_speeds_mps, profiles, options));
      if (options.show_progress) {
        const GeneralizationRow& r = report.rows.back();
        std::cerr << "generalization: " << family << " at " << eps << " m: " << r.elements << " elements, held-out";
        for (std::size_t i = 0; i < options.at_m.size(); ++i) {
          std::cerr << " " << options.at_m[i] << " m " << r.coverage[i];
        }
        std::cerr << " (" << r.build_seconds << " s)\n";
      }
    }
  }
  return report;
}

}  // namespace covernet::trajset
