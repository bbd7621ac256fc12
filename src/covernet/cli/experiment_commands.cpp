// `covernet experiment`: the paper's whole study from one config (experiment/), resumable:
// a rerun skips the stages that are complete. Progress on stderr; the JSON summary last
// on stdout.

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/environment.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/experiment/config.hpp"
#include "covernet/experiment/experiment.hpp"

namespace covernet::cli {

namespace {

struct ExperimentArgs {
  std::string config, out, dataroot, only, device;  // device: overrides every learned model's
  bool quiet = false;
};

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (!name.empty()) names.push_back(name);
  }
  return names;
}

int run_experiment_command(const ExperimentArgs& a) {
  experiment::ExperimentConfig config = experiment::load_experiment_config(a.config);
  if (!a.device.empty()) {
    if (!config::valid_device_name(a.device)) {
      throw InputError("--device '" + a.device + "': must be auto, cpu, cuda or cuda:N");
    }
    config.training.device = a.device;
    for (auto& m : config.models) m.training.device = a.device;
  }
  experiment::ExperimentOptions options;
  options.run_dir = a.out;
  options.dataroot_override = a.dataroot;
  options.only = split_names(a.only);
  for (const std::string& name : options.only) {
    if (!config.find_model(name)) {
      std::string list;
      for (const auto& m : config.models) list += (list.empty() ? "" : ", ") + m.name;
      throw InputError("--only: '" + name + "' is not a model of " + a.config + " (" + list + ")");
    }
  }
  if (config.data.source == experiment::DataSource::kNuScenes && config.data.dataroot.empty() && a.dataroot.empty()) {
    throw InputError(located(a.config, "data.dataroot: not given (put it in the config or pass --dataroot)"));
  }
  options.show_progress = !a.quiet;
  options.distributed = distributed_env_from_environment();
  options.follower_wait_s = experiment_follower_wait_s();
  const experiment::ExperimentResult result = experiment::run_experiment(config, options);
  print_summary(result.summary);
  return 0;
}

}  // namespace

void add_experiment_commands(CLI::App& app, Action& action) {
  auto args = std::make_shared<ExperimentArgs>();
  CLI::App* c = app.add_subcommand(
      "experiment", "The paper's study end to end (data, sets, training, evaluation, report); resumable");
  c->add_option("--config", args->config, "Experiment config JSON (configs/demo.json, ...)")->required();
  c->add_option("--out", args->out, "Run folder: stages/, sets/, models/, figures/, results.md, index.html")
      ->required();
  c->add_option("--dataroot", args->dataroot, "nuScenes dataroot (replaces data.dataroot of a nuscenes config)");
  c->add_option("--only", args->only, "Models to run, comma separated (default: all of the config)");
  c->add_option("--device", args->device,
                "auto | cpu | cuda | cuda:N for every learned model's training and evaluation (overrides the "
                "config; a stage trained elsewhere is not redone)");
  c->add_flag("--quiet", args->quiet, "No progress on stderr");
  c->callback([&action, args] { action = [args] { return run_experiment_command(*args); }; });
}

}  // namespace covernet::cli
