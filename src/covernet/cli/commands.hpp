#pragma once
// The CLI is thin: each subcommand maps flags onto a module's Options, calls the
// library, prints progress on stderr and, as its last stdout line, one JSON object.

#include <CLI/CLI.hpp>
#include <functional>

namespace covernet::cli {

// What a parsed subcommand will do; returns the process exit code.
using Action = std::function<int()>;

// `covernet trajset {fixed, coverage, info, sample, curve, dynamic, hybrid, expand, plot}`.
void add_trajset_commands(CLI::App& app, Action& action);

// `covernet synth`: a deterministic synthetic world written as a nuScenes dataroot.
void add_synth_commands(CLI::App& app, Action& action);

// `covernet nuscenes {info, helper, futures}`.
void add_nuscenes_commands(CLI::App& app, Action& action);

// `covernet predict` (physics baselines -> submission JSON) and `covernet evaluate`
// (submission JSON -> METRICS.json).
void add_predict_commands(CLI::App& app, Action& action);

// `covernet raster`: input rasters (single token or a whole split), raster/.
void add_raster_commands(CLI::App& app, Action& action);

// `covernet train` (libtorch; only when built with it).
void add_train_commands(CLI::App& app, Action& action);

// `covernet experiment`: the paper's study end to end.
void add_experiment_commands(CLI::App& app, Action& action);

}  // namespace covernet::cli
