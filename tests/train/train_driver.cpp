// A small training process for the fault and distributed tests: the tiny model on
// synthetic samples through train_on, exactly as `covernet train` runs a real config
// (RUN_DIR lock, checkpoints, resume, RANK/WORLD_SIZE/MASTER_ADDR/MASTER_PORT).
//
//   train_driver --out RUN_DIR [--resume] [--epochs N] [--samples N] [--batch B]
//                [--every K] [--optimizer sgd|adam] [--render-delay-ms MS] [--dump FILE]
// --dump writes the final parameters and buffers (torch::save of a tensor list) from
// every rank, for comparing runs. Exit 0 done, 1 input error (e.g. RUN_DIR in use).

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "covernet/core/error.hpp"
#include "covernet/train/trainer.hpp"
#include "tiny_model.hpp"

int main(int argc, char** argv) {
  using namespace covernet;
  std::string out, dump, optimizer = "sgd";
  bool resume = false;
  int epochs = 3, samples = 24, batch = 4, every = 1, delay_ms = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << "missing value after " << a << "\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--out") out = value();
    else if (a == "--resume") resume = true;
    else if (a == "--epochs") epochs = std::stoi(value());
    else if (a == "--samples") samples = std::stoi(value());
    else if (a == "--batch") batch = std::stoi(value());
    else if (a == "--every") every = std::stoi(value());
    else if (a == "--optimizer") optimizer = value();
    else if (a == "--render-delay-ms") delay_ms = std::stoi(value());
    else if (a == "--dump") dump = value();
    else {
      std::cerr << "unknown argument " << a << "\n";
      return 2;
    }
  }
  try {
    train::TrainConfig config = testing::tiny_config();
    config.epochs = epochs;
    config.batch_size = batch;
    config.checkpoint_every_steps = every;
    const auto parsed_optimizer = covernet::config::parse<covernet::config::Optimizer>(optimizer);
    if (!parsed_optimizer) {
      std::cerr << "train_driver: --optimizer " << optimizer << ": not one of " << covernet::config::choices<covernet::config::Optimizer>() << "\n";
      return 2;
    }
    config.optimizer = *parsed_optimizer;
    train::TrainInputs inputs = testing::tiny_inputs(samples, 11, 8);
    inputs.render = [delay_ms](const data::AgentSample& s, std::span<std::uint8_t> rgb) {
      if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      testing::synthetic_render(s, rgb);
    };
    inputs.make_model = testing::make_tiny_model;
    train::RunOptions options;
    options.resume = resume;
    options.show_progress = false;
    options.distributed = covernet::config::parse_distributed_env([](const char* name) { return std::getenv(name); });
    train::set_compute_threads(config.threads);
    train::TrainTestHooks hooks;
    if (!dump.empty()) {
      hooks.on_return = [&dump](const model::TrajectoryModelImpl& m) {
        torch::save(train::model_state_tensors(m), dump);
      };
    }
    const train::TrainResult r = train::train_on(config, inputs, out, options, hooks);
    std::cout << "{\"epochs_done\": " << r.epochs_done << ", \"steps_done\": " << r.steps_done << "}\n";
    return 0;
  } catch (const InputError& e) {
    std::cerr << "train_driver: error: " << e.what() << "\n";
    return 1;
  }
}
