// train_bench: the training step of the learned models in libtorch C++ against the same
// step in PyTorch-Python 1.13 (bench/train_step.py, run via popen in the same run), and
// the loader's throughput (rasters made on the fly, samples/s) against the step rate.
//
//   build/bench/train_bench [--steps N] [--threads T] [--loader-threads L] [--quick]
//                           [--case BACKBONE:SIZE] [--batch B] [--no-python] [--compare-malloc]
// Step: MTP (3 modes) on ResNet-18 at 224x224 and ResNet-50 at 500x500, batch 8, SGD
// momentum 0.9, median of N steps after one warm-up. Loader: nuScenes mini (../shared)
// mini_train, rasters at each size, batches of 8. --quick: ResNet-18 only. --case: that
// backbone and size only (e.g. resnet18:200, the shipped mini study's), --batch its batch.
// The allocator is set as the covernet CLI sets it (core/tensor_memory.hpp: freed tensor
// memory kept for reuse), and the PyTorch-Python side gets the same settings through
// GLIBC_TUNABLES, unless the environment already tunes malloc. --compare-malloc: the first
// case's C++ step is first timed with glibc's defaults (the process's state at start),
// then with the kept memory, and the ratio is printed.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/core/tensor_memory.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/model/trajectory_model.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "covernet/train/loader.hpp"
#include "python_side.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;
using namespace covernet;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double cpp_step_s(const std::string& backbone, int size, int batch, int steps) {
  model::ModelConfig config;
  config.kind = covernet::config::ModelKind::kMtp;
  config.num_modes = 3;
  config.backbone = *covernet::config::parse<covernet::config::Backbone>(backbone);
  config.input_rows = size;
  config.input_cols = size;
  torch::manual_seed(0);
  auto net = model::make_model(config);
  net->train();
  torch::optim::SGD optimizer(net->parameters(), torch::optim::SGDOptions(1e-4).momentum(0.9).weight_decay(5e-4));
  const auto images = torch::rand({batch, 3, size, size});
  // Speed, acceleration, yaw rate, all known (the state tensor's validity flags at 1).
  const auto state = torch::cat({torch::rand({batch, 3}), torch::ones({batch, 3})}, 1);
  const auto future = torch::rand({batch, config.horizon_points, 2});
  auto step = [&] {
    optimizer.zero_grad();
    const auto out = net->forward(images, state);
    net->loss(out, state, future).backward();
    optimizer.step();
  };
  step();  // warm-up
  std::vector<double> times;
  for (int i = 0; i < steps; ++i) {
    const auto t0 = Clock::now();
    step();
    times.push_back(seconds_since(t0));
  }
  return median(times);
}

// The Python step, or a null json with the reason on stderr.
json python_step(const std::string& backbone, int size, int batch, int steps, int threads, bool kept_memory) {
  const std::string script = std::string(COVERNET_SOURCE_DIR) + "/bench/train_step.py";
  const std::string cmd = bench::same_malloc_prefix(kept_memory) + bench::debian_python() + " " + script + " " +
                          backbone + " " + std::to_string(size) + " " + std::to_string(batch) + " " +
                          std::to_string(steps) + " " + std::to_string(threads) + " 2>/dev/null";
  return bench::run_python_json(cmd, "train_bench", "apt-get install python3-torch python3-torchvision");
}

// Loader throughput in samples/s: real mini_train samples rastered at `size`, batches of 8.
json loader_rate(const data::nuscenes::Tables& tables, int size, int threads) {
  raster::RasterOptions params;
  params.resolution_m_per_px = 50.0 / size;  // the default 50 m x 50 m view at `size` pixels
  train::SplitSamples split = train::load_split_samples(tables, "mini_train", 12, 96);
  train::LoaderOptions o;
  o.rows = params.rows();
  o.cols = params.cols();
  o.threads = threads;
  o.prefetch_batches = 2 * threads;
  const raster::Rasterizer rasterizer(tables, params);
  train::RenderFn render = [&](const data::AgentSample& s, std::span<std::uint8_t> rgb) {
    rasterizer.render_into(s.token(), rgb);
  };
  // Warm the map index (built on first use) outside the measurement.
  std::vector<std::uint8_t> warm(static_cast<std::size_t>(o.rows) * o.cols * 3);
  render(split.samples.front(), warm);
  const auto jobs = train::epoch_batches(split.samples.size(), 8, 0, 0, {.shuffle = true, .drop_last = true});
  const auto t0 = Clock::now();
  train::BatchLoader loader(split.samples, render, jobs, o);
  std::size_t n = 0;
  while (auto b = loader.next()) n += b->samples.size();
  const double s = seconds_since(t0);
  return {{"size", o.rows}, {"samples", n}, {"threads", threads}, {"samples_per_s", n / s}};
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 3, threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int loader_threads = threads;
  int batch = 8;
  bool quick = false, python = true, compare_malloc = false;
  std::string only_case;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--steps" && i + 1 < argc) steps = std::stoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--loader-threads" && i + 1 < argc) loader_threads = std::stoi(argv[++i]);
    else if (a == "--quick") quick = true;
    else if (a == "--case" && i + 1 < argc) only_case = argv[++i];
    else if (a == "--batch" && i + 1 < argc) batch = std::stoi(argv[++i]);
    else if (a == "--no-python") python = false;
    else if (a == "--compare-malloc") compare_malloc = true;
    else {
      std::cerr << "usage: train_bench [--steps N] [--threads T] [--loader-threads L] [--quick] "
                   "[--case BACKBONE:SIZE] [--batch B] [--no-python] [--compare-malloc]\n";
      return 2;
    }
  }
  torch::set_num_threads(threads);
  const fs::path mini = fs::path(COVERNET_SHARED_DATA) / "nuscenes-mini-real";
  std::optional<data::nuscenes::Tables> tables;
  if (fs::exists(mini / "v1.0-mini")) {
    tables.emplace(data::nuscenes::Tables::load(mini, "v1.0-mini"));
  } else {
    std::cerr << "train_bench: " << mini << " absent: no loader figures\n";
  }
  std::vector<std::pair<std::string, int>> cases = {{"resnet18", 224}};
  if (!quick) cases.emplace_back("resnet50", 500);
  if (!only_case.empty()) {
    const auto colon = only_case.find(':');
    if (colon == std::string::npos) {
      std::cerr << "train_bench: --case " << only_case << ": expected BACKBONE:SIZE, e.g. resnet18:200\n";
      return 2;
    }
    cases = {{only_case.substr(0, colon), std::stoi(only_case.substr(colon + 1))}};
  }
  const bool env_malloc = core::environment_tunes_malloc(std::getenv);
  std::optional<double> default_malloc_step;
  if (compare_malloc && !env_malloc) {
    default_malloc_step = cpp_step_s(cases.front().first, cases.front().second, batch, steps);
  }
  const bool kept_memory = core::keep_freed_tensor_memory_unless_environment_tunes_malloc(std::getenv);
  std::cout << (kept_memory ? "freed tensor memory kept (core/tensor_memory.hpp)" : "malloc as the environment sets it")
            << "\n";
  std::cout << "train step, batch " << batch << ", " << threads << " torch threads, median of " << steps
            << " steps (CPU)\n";
  json all = json::array();
  for (const auto& [backbone, size] : cases) {
    const double cpp = cpp_step_s(backbone, size, batch, steps);
    const json py = python ? python_step(backbone, size, batch, steps, threads, kept_memory) : json(nullptr);
    json row = {{"backbone", backbone}, {"size", size}, {"batch", batch}, {"cpp_step_s", cpp},
                {"cpp_samples_per_s", batch / cpp}};
    std::printf("  %-9s %3dx%-3d  C++ libtorch %7.3f s/step (%6.1f samples/s)", backbone.c_str(), size, size, cpp,
                batch / cpp);
    if (!py.is_null()) {
      const double p = py.at("median_step_s").get<double>();
      row["python_step_s"] = p;
      std::printf("   PyTorch-Python %7.3f s/step   C++/Python %.2f", p, cpp / p);
    }
    std::printf("\n");
    if (default_malloc_step && all.empty()) {
      row["cpp_step_s_default_malloc"] = *default_malloc_step;
      std::printf("  %-9s %3dx%-3d  C++ libtorch, glibc's default malloc %7.3f s/step: kept memory %.2fx as fast\n",
                  backbone.c_str(), size, size, *default_malloc_step, *default_malloc_step / cpp);
    }
    if (tables) {
      const json l = loader_rate(*tables, size, loader_threads);
      row["loader"] = l;
      const double rate = l.at("samples_per_s").get<double>();
      std::printf("  %-9s %3dx%-3d  loader %d threads: %7.1f samples/s = %.1fx the step's %6.1f samples/s\n",
                  backbone.c_str(), size, size, loader_threads, rate, rate / (batch / cpp), batch / cpp);
    }
    all.push_back(row);
  }
  const json summary = {{"bench", "train"}, {"threads", threads}, {"kept_tensor_memory", kept_memory}, {"results", all}};
  std::cout << summary.dump() << "\n";
  return 0;
}
