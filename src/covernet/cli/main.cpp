// covernet: multimodal trajectory prediction with trajectory sets (CoverNet, CVPR 2020).

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/tensor_memory.hpp"

int main(int argc, char** argv) {
  // Training and inference steps reuse their tensor buffers instead of page-faulting them
  // in again each step (core/tensor_memory.hpp: 2x on a CPU training step).
  covernet::core::keep_freed_tensor_memory_unless_environment_tunes_malloc(std::getenv);
  CLI::App app{"covernet: multimodal trajectory prediction with trajectory sets"};
  app.require_subcommand(1);
  covernet::cli::Action action;
  covernet::cli::add_trajset_commands(app, action);
  covernet::cli::add_synth_commands(app, action);
  covernet::cli::add_nuscenes_commands(app, action);
  covernet::cli::add_predict_commands(app, action);
#ifdef COVERNET_CLI_RASTER
  covernet::cli::add_raster_commands(app, action);
#endif
#ifdef COVERNET_CLI_TRAIN
  covernet::cli::add_train_commands(app, action);
#endif
#ifdef COVERNET_CLI_EXPERIMENT
  covernet::cli::add_experiment_commands(app, action);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return action ? action() : 0;
  } catch (const covernet::TrainingFailure& e) {
    std::cerr << "covernet: training failed: " << e.what() << "\n";
    return 4;
  } catch (const covernet::InputError& e) {
    std::cerr << "covernet: error: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "covernet: error: " << e.what() << "\n";
    return 1;
  } catch (const nlohmann::json::exception& e) {
    std::cerr << "covernet: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "covernet: internal error: " << e.what() << "\n";
    return 3;
  }
}
