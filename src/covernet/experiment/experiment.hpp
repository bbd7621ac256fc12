#pragma once
// The paper's whole study as one resumable job (`covernet experiment`). Stages, in order
// (each recorded in RUN_DIR/stages/, stage.hpp; skipped on a rerun when complete):
//   data            the synthetic world written as a nuScenes dataroot into
//                   RUN_DIR/data/world, or a check of an existing dataroot; either
//                   way the train, select and val splits must not share scenes
//   futures         agent-frame futures and states of the train and val splits
//                   (RUN_DIR/sets/{train,val}_{futures,states}.npy)
//   set/<name>      each trajectory set (fixed / dynamic / hybrid, config.hpp names them)
//                   and its coverage of the val futures
//   curve           set size for 100% coverage versus epsilon, fixed and hybrid (Fig. 5)
//   train/<model>   each learned model trained into RUN_DIR/models/<model>/train
//                   (train::train, resumed from its checkpoints after an interruption),
//                   its best epoch picked on the select split; with training.seeds one
//                   train/<model>/seed<S> per seed into models/<model>/seed<S>/train
//   eval/<model>    predictions on the val split (submission JSON), the devkit's and the
//                   paper's metrics, HitRate_{k,d} for k = 1 .. hit_k_max, bootstrap
//                   intervals over agents; per seed eval/<model>/seed<S>, then
//                   eval/<model> their mean and standard deviation
//   report          results.md, results.json, figures/*.png, index.html
// The learned stages exist only in a build with libtorch (built_with_training()); a config
// that selects a learned model in a build without it fails before any work, saying so.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/distributed_env.hpp"
#include "covernet/experiment/config.hpp"

namespace covernet::experiment {

struct ExperimentOptions {
  std::filesystem::path run_dir;  // created when missing
  // Replaces data.dataroot of a nuscenes config (the command line's --dataroot).
  std::filesystem::path dataroot_override;
  // Model names to run (all configured ones when empty); the report shows every model
  // whose evaluation is complete, the others listed as not run.
  std::vector<std::string> only;
  bool show_progress = true;
  // The process group (the CLI reads RANK, WORLD_SIZE, ...). Rank 0 runs and records every
  // stage; the other ranks wait for its records (at most follower_wait_s for each) and
  // join it in training.
  config::DistributedEnv distributed;
  double follower_wait_s = 6 * 3600.0;

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// Test-only hooks, kept apart from the user's options.
struct ExperimentTestHooks {
  // Throw inside the named stage after it has written part of its outputs, as an
  // interruption would leave it.
  std::string fail_in_stage;
};

struct ExperimentResult {
  nlohmann::json summary;  // the CLI's closing JSON line: stages ran/skipped, rows, paths
  std::filesystem::path report_md, report_json, index_html;
};

// Whether this build has the learned models (covernet_train linked in).
bool built_with_training();

// Each stage's inputs carry its algorithm's version (kStageAlgorithms in experiment.cpp),
// raised whenever what a stage computes changes, so that a rerun after such a change does
// not reuse a stale stage.
//
// Runs every stage that is not complete. Throws InputError for bad input (data, a
// selected model the build cannot run, an unknown model name in options.only) and
// whatever a stage throws; what finished stays recorded, so a rerun resumes.
ExperimentResult run_experiment(const ExperimentConfig& config, const ExperimentOptions& options,
                                const ExperimentTestHooks& hooks = {});

}  // namespace covernet::experiment
