#pragma once
// The held-out protocol for trajectory sets: a set is only as good as its coverage of
// futures it has never seen. Every family is built from the train futures, at each of a
// list of epsilons, and measured on test futures from other scenes or places: coverage
// at a few distances against the elements an agent gets (the set's size for it). Plotted
// as coverage (up) against elements per agent (across), each family is a curve; the
// further up and to the left, the better (the Pareto view).
//
// Families: "fixed" (the greedy cover of the train futures), "dynamic" (pruned control
// profiles, each test future measured from its own speed), "hybrid" (the joint greedy,
// hybrid_set.hpp's default: the smallest of joint, profiles-first and fixed) and
// "hybrid_profiles_first" (the paper's order); beyond the paper, "speed_fixed" and
// "speed_hybrid": speed-conditioned sets (speed_conditioned_set.hpp) with a fixed cover
// or a joint hybrid per speed bin, whose elements per agent vary with the agent's speed.

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "covernet/trajset/augment.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::trajset {

// A built set measured once more, narrowed per test agent by what the caller knows of
// the agents and trajset does not (their maps: eval/on_road_set.hpp's drivable-area
// filter, which `covernet trajset generalization --test-tokens` supplies).
struct NarrowedCoverage {
  double mean_elements = 0.0;     // elements per test agent after narrowing
  std::size_t max_elements = 0;
  std::vector<double> coverage;   // per GeneralizationOptions::at_m
};
// Called with each row's set (a fixed, dynamic or hybrid set as one bin).
using NarrowSet = std::function<NarrowedCoverage(const SpeedConditionedSet& set)>;

struct GeneralizationOptions {
  std::vector<double> build_epsilons_m{1.0, 2.0, 3.0, 4.0, 5.0, 8.0};  // each family at each
  std::vector<double> at_m{1.0, 2.0, 4.0};                              // coverage measured at
  std::vector<std::string> families{"fixed", "dynamic", "hybrid", "hybrid_profiles_first"};
  DynamicSetModel model;  // of the dynamic families (its horizon is set to the futures')
  // Bins, overlap and merging of the speed_* families (family, epsilon and model are set
  // per row).
  SpeedConditionedOptions speed;
  // The fixed and speed_fixed families: stop each greedy at this gain (fixed_cover.hpp).
  std::size_t min_gain = 1;
  // The fixed and speed_fixed families: this many refine_to_means iterations after each
  // greedy (refine_to_means.hpp; 0: none). <= 100.
  std::size_t refine_iterations = 0;
  // Transforms of the train futures every family is built from (augment.hpp); the train
  // coverage is still measured on the futures as recorded.
  AugmentOptions augment;
  // Also measure the candidate ceiling (below): every test future against every
  // candidate. As costly as nearest_elements of all candidates: off by default.
  bool candidate_ceiling = false;
  // When set, every row's set is also measured narrowed (GeneralizationRow::narrowed).
  NarrowSet narrow;
  bool show_progress = true;

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// One set: a family built at one epsilon, measured on the test futures.
struct GeneralizationRow {
  std::string family;
  double build_epsilon_m = 0.0;
  // Elements per agent: the most any test agent gets, and the mean over the test agents
  // (equal, except for the speed_* families, whose bins differ in size).
  std::size_t elements = 0;
  double mean_elements = 0.0;
  std::size_t elements_dynamic = 0;  // of which control profiles (the most in any bin)
  std::size_t bins = 1;              // speed bins (speed_* families)
  std::vector<double> coverage;      // per options.at_m: fraction of test futures within it
  double train_coverage = 0.0;       // of the train futures as recorded, within build_epsilon_m
  double build_seconds = 0.0;
  std::optional<NarrowedCoverage> narrowed;  // with GeneralizationOptions::narrow
};

// How much of the held-out gap any set can close that is made of the candidates: the
// coverage of the test futures when every candidate the sets are built from (the train
// futures, augmented) is an element. No fixed or speed_fixed set without refinement
// covers more, since its elements are some of those candidates; a refined, dynamic or
// hybrid set may. Per GeneralizationOptions::at_m.
struct CandidateCeiling {
  std::vector<double> all;  // every candidate, whatever its speed: the fixed family's bound
  // Each test future against the candidates its own speed bin is built from (the bins of
  // options.speed for these candidates): the speed_fixed family's bound.
  std::vector<double> speed_bin;
  std::size_t speed_bins = 0;
  double seconds = 0.0;
};

struct GeneralizationReport {
  std::size_t n_train = 0, n_test = 0, n_profiles_grid = 0;
  std::size_t n_built_from = 0;  // the train futures after augmentation (n_train without)
  std::vector<double> at_m;
  std::vector<GeneralizationRow> rows;  // family by family, epsilons ascending
  std::optional<CandidateCeiling> ceiling;  // when options.candidate_ceiling
};

// Throws InputError for invalid options, unknown families, horizons that differ, speeds
// that are not one per future, and non-finite futures or speeds.
GeneralizationReport held_out_coverage(const TrajectorySet& train, std::span<const float> train_speeds_mps,
                                       const TrajectorySet& test, std::span<const float> test_speeds_mps,
                                       const std::vector<ControlProfile>& profiles,
                                       const GeneralizationOptions& options);

}  // namespace covernet::trajset
