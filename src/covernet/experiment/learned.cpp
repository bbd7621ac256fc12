#include "covernet/experiment/learned.hpp"

#include "covernet/core/error.hpp"

#ifdef COVERNET_EXPERIMENT_WITH_TRAIN
#include "covernet/train/train.hpp"
#endif

namespace covernet::experiment {

#ifdef COVERNET_EXPERIMENT_WITH_TRAIN

bool learned_models_available() { return true; }

nlohmann::json check_train_config(const nlohmann::json& train_json, const std::string& where) {
  return train::to_json(train::parse_train_config(train_json, where));
}

TrainOutcome train_learned_model(const nlohmann::json& train_json, const std::string& where,
                                 const std::filesystem::path& run_dir, bool resume) {
  const train::TrainConfig config = train::parse_train_config(train_json, where);
  const train::TrainResult result = train::train(config, run_dir, resume);
  return {result.best_checkpoint, result.epochs_done, result.best_val_min_ade_5};
}

std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables& tables, int top) {
  return train::load_predictor(checkpoint, tables, top);
}

#else

namespace {
[[noreturn]] void no_libtorch(const std::string& what) {
  throw InputError(what + ": this build of covernet has no libtorch (covernet_train was not built), so the "
                          "learned models (covernet, mtp, multipath) cannot run; install libtorch-dev "
                          "(scripts/install-deps), rebuild, or select only the physics baselines with --only");
}
}  // namespace

bool learned_models_available() { return false; }

nlohmann::json check_train_config(const nlohmann::json&, const std::string& where) { no_libtorch(where); }

TrainOutcome train_learned_model(const nlohmann::json&, const std::string& where, const std::filesystem::path&,
                                 bool) {
  no_libtorch(where);
}

std::unique_ptr<predict::Predictor> load_learned_predictor(const std::filesystem::path& checkpoint,
                                                           const data::nuscenes::Tables&, int) {
  no_libtorch(checkpoint.string());
}

#endif

}  // namespace covernet::experiment
