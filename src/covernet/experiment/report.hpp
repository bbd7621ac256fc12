#pragma once
// The experiment's report in RUN_DIR: results.md and results.json (the paper's Table 1
// columns plus the devkit's MissRate and OffRoadRate, one row per model), the figures
// (PNG, RUN_DIR/figures/) and index.html showing both with relative links:
//   figures/coverage_curve.png      Fig. 5: set size for 100% coverage versus epsilon
//   figures/hit_rate_vs_k.png       Fig. 6: HitRate_{k, d} versus k, every model
//   figures/examples.png            Fig. 4: several models' top modes over the same inputs
//   figures/set_<name>.png          Fig. 7: fixed sets; dynamic / hybrid ones as
//   figures/set_<name>_<v>mps.png   materialised at each picture speed

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/experiment/config.hpp"

namespace covernet::experiment {

struct ReportInput {
  const ExperimentConfig* config = nullptr;
  std::filesystem::path run_dir;
  // One per evaluated model, in config order: the eval stage's "row" (see experiment.cpp:
  // model, label, kind, modes, n, minADE_1.., FDE, HitRate_5_2m, MissRate_5_2m,
  // OffRoadRate, hit_rate_by_k, predictions).
  std::vector<nlohmann::json> rows;
  std::vector<std::pair<std::string, std::string>> pending;  // model, why not in the table
  std::vector<nlohmann::json> sets;  // the set stages' summaries (name, kind, k, file, coverage)
  nlohmann::json curve;              // the curve stage's summary (null when none)
  nlohmann::json data;               // the data and futures stages' summaries
  // Where each learned model was trained: training stage name -> machine_record() of the
  // process that ran it (stages run before this record existed are absent).
  nlohmann::json trained_on = nlohmann::json::object();
  const data::nuscenes::PredictHelper* helper = nullptr;  // example pictures (may be null)
  bool show_progress = true;
};

// The machine this process runs on, as results.json and the training stages record it:
// {"cpu", "logical_cores", "learned_models" (learned_models_backend())}. Results from
// different CPUs differ by more than their seeds' spread (core/machine.hpp).
nlohmann::json machine_record();

// The column names of results.md in order, and the JSON keys of a row they show.
struct Column {
  std::string title, key;
};
std::vector<Column> table_columns(double hit_distance_m);

// Writes everything above; returns the files written, relative to RUN_DIR.
std::vector<std::string> write_report(const ReportInput& input);

// results.md's table (GitHub markdown), for tests and the README. Cells: strings as they
// are, integers in full, rates (HitRate*, MissRate*, OffRoadRate) with 3 decimals, other
// numbers with 2, a missing or null value as "–"; a number followed by " ± <std>" when the
// row has "std" for it (a model trained once per seed) and " [<low>, <high>]" when it has
// "ci95" (the bootstrap interval over agents).
std::string markdown_table(const std::vector<nlohmann::json>& rows, double hit_distance_m);

// results.md's trajectory-set table: one row per set summary (name, kind, epsilon_m as
// %.3g, k, "(k_dynamic dynamic)" for hybrids, then val_coverage[i].covered as a
// percentage with 1 decimal, one column per coverage epsilon).
std::string sets_markdown(const std::vector<nlohmann::json>& sets, const std::vector<double>& coverage_epsilons_m);

// The held-out view of every set family (issue 17): figures/sets_heldout_<d>m.png plots,
// for d = coverage_epsilons_m[which], each set's val coverage within d against the
// elements an agent gets (k; a speed-conditioned set's mean over the val agents), one
// line per kind. Sets without val coverage are left out; false when none is left.
bool write_sets_pareto(const std::vector<nlohmann::json>& sets, const std::vector<double>& coverage_epsilons_m,
                       std::size_t which, const std::filesystem::path& out);

// Fig. 4's columns: the rows of evaluation.example_models in that order; without them,
// up to four rows, learned models (covernet, mtp, multipath) first, shown in row order.
std::vector<const nlohmann::json*> example_rows(const EvaluationConfig& evaluation,
                                                const std::vector<nlohmann::json>& rows);

// Fig. 4's agents from (|final lateral offset| (m), token) candidates: `count` of them
// (fewer when candidates are few or picks repeat) from the top 60% by offset, evenly
// spread from the 2nd percentile, largest offset first, ties by token.
std::vector<std::string> example_tokens(std::vector<std::pair<double, std::string>> candidates, int count);

}  // namespace covernet::experiment
