// `covernet train --config CONFIG --out RUN_DIR [--resume]`: trains a learned model
// (CoverNet, MTP, MultiPath) from one config file into RUN_DIR; data-parallel when
// started once per rank with RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (as torchrun
// sets them). Progress on stderr; the last stdout line is a JSON summary (rank 0 only).

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/environment.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/train/train.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::cli {

namespace {

struct TrainArgs {
  std::string config, out, device;  // device: overrides the config's
  bool resume = false;
};

int run_train(const TrainArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  train::TrainConfig config = train::load_train_config(a.config);
  if (!a.device.empty()) {
    if (!config::valid_device_name(a.device)) {
      throw InputError("--device '" + a.device + "': must be auto, cpu, cuda or cuda:N");
    }
    config.device = a.device;
  }
  train::RunOptions options;
  options.resume = a.resume;
  options.distributed = distributed_env_from_environment();
  const train::DistributedEnv& env = options.distributed;
  std::error_code ec;
  const std::filesystem::path last = std::filesystem::path(a.out) / "last.pt";
  if (env.is_main() && !a.resume &&
      (std::filesystem::exists(last, ec) || std::filesystem::exists(std::filesystem::path(last).concat(".prev"), ec))) {
    throw InputError(located(a.out, "already holds a training run (last.pt); pass --resume to continue it, or "
                                    "choose an empty RUN_DIR"));
  }
  train::set_compute_threads(config.threads);
  const train::TrainResult r = train::train(config, a.out, options);
  if (env.is_main()) {
    print_summary({{"command", "train"},
                   {"config", a.config},
                   {"out", a.out},
                   {"model", std::string(config::name(config.model.kind))},
                   {"epochs_done", r.epochs_done},
                   {"steps_done", r.steps_done},
                   {"best_val_minADE_5", r.best_val_min_ade_5},
                   {"select_split", config.selection_split()},
                   {"best", r.best_checkpoint.string()},
                   {"last", r.last_checkpoint.string()},
                   {"world_size", env.world_size},
                   {"device", config.device},
                   {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
  }
  return 0;
}

}  // namespace

void add_train_commands(CLI::App& app, Action& action) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* c = app.add_subcommand(
      "train", "Train CoverNet / MTP / MultiPath from a config into RUN_DIR (checkpoints, log.jsonl, best.pt); "
               "data-parallel over processes with RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT");
  c->add_option("--config", args->config, "Training config JSON (docs/training.md)")->required();
  c->add_option("--out", args->out, "RUN_DIR: created; refused when another run holds it")->required();
  c->add_flag("--resume", args->resume, "Continue from RUN_DIR's last intact checkpoint (a fresh start if none)");
  c->add_option("--device", args->device,
                "auto | cpu | cuda | cuda:N: overrides the config's device (a run may move between devices on resume)");
  c->callback([&action, args] { action = [args] { return run_train(*args); }; });
}

}  // namespace covernet::cli
