#include "covernet/experiment/learned.hpp"

#include "covernet/core/error.hpp"

#ifdef COVERNET_EXPERIMENT_WITH_TRAIN
#include "covernet/train/train.hpp"
#include "covernet/train/trainer.hpp"

#include <torch/torch.h>
#include <torch/version.h>
#endif

namespace covernet::experiment {

#ifdef COVERNET_EXPERIMENT_WITH_TRAIN

bool learned_models_available() { return true; }

std::string learned_models_backend() {
  std::string s = "libtorch " + std::to_string(TORCH_VERSION_MAJOR) + "." + std::to_string(TORCH_VERSION_MINOR) +
                  "." + std::to_string(TORCH_VERSION_PATCH);
  if (!torch::cuda::is_available()) return s + ", CPU only";
  const auto n = torch::cuda::device_count();
  return s + ", CUDA, " + std::to_string(n) + (n == 1 ? " GPU" : " GPUs") + " visible";
}

TrainOutcome train_learned_model(const config::TrainConfig& config, const std::filesystem::path& run_dir,
                                 bool resume, bool show_progress, const config::DistributedEnv& distributed) {
  train::RunOptions options;
  options.resume = resume;
  options.show_progress = show_progress;
  options.distributed = distributed;
  train::set_compute_threads(config.threads);
  const train::TrainResult result = train::train(config, run_dir, options);
  return {result.best_checkpoint, result.epochs_done, result.best_val_min_ade_5};
}

std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables& tables, int top,
                                                           const std::string& device) {
  return train::load_predictor(checkpoint, tables, top, device);
}

#else

namespace {
[[noreturn]] void no_libtorch(const std::string& what) {
  throw InputError(what + ": this build of covernet has no libtorch (covernet_train was not built), so the "
                          "learned models (covernet, mtp, multipath) cannot run; install libtorch-dev "
                          "(scripts/install-deps), rebuild, or run only the physics baselines");
}
}  // namespace

bool learned_models_available() { return false; }

std::string learned_models_backend() { return "none (built without libtorch)"; }

TrainOutcome train_learned_model(const config::TrainConfig&, const std::filesystem::path& run_dir, bool, bool,
                                 const config::DistributedEnv&) {
  no_libtorch(run_dir.string());
}

std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables&, int, const std::string&) {
  no_libtorch(checkpoint.string());
}

#endif

}  // namespace covernet::experiment
