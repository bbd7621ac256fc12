// train_bench: the training step of the learned models in libtorch C++ against the same
// step in PyTorch-Python 1.13 (bench/train_step.py, run via popen in the same run), and
// the loader's throughput (rasters made on the fly, samples/s) against the step rate.
//
//   build/bench/train_bench [--steps N] [--threads T] [--loader-threads L] [--quick]
// Step: MTP (3 modes) on ResNet-18 at 224x224 and ResNet-50 at 500x500, batch 8, SGD
// momentum 0.9, median of N steps after one warm-up. Loader: nuScenes mini (../shared)
// mini_train, rasters at each size, batches of 8. --quick: ResNet-18 only.

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/model/trajectory_model.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "covernet/train/loader.hpp"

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
json python_step(const std::string& backbone, int size, int batch, int steps, int threads) {
  const std::string script = std::string(COVERNET_SOURCE_DIR) + "/bench/train_step.py";
  // Debian's interpreter, where python3-torch installs (a pyenv python3 on PATH lacks it).
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " " + script + " " + backbone + " " + std::to_string(size) + " " +
                          std::to_string(batch) + " " + std::to_string(steps) + " " + std::to_string(threads) +
                          " 2>/dev/null";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return nullptr;
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  const int status = ::pclose(pipe);
  if (status != 0 || out.empty()) {
    std::cerr << "train_bench: the PyTorch-Python side did not run (apt-get install python3-torch "
                 "python3-torchvision); skipping it\n";
    return nullptr;
  }
  try {
    return json::parse(out.substr(0, out.find('\n')));
  } catch (const json::exception&) {
    return nullptr;
  }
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
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--steps" && i + 1 < argc) steps = std::stoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--loader-threads" && i + 1 < argc) loader_threads = std::stoi(argv[++i]);
    else if (a == "--quick") quick = true;
    else {
      std::cerr << "usage: train_bench [--steps N] [--threads T] [--loader-threads L] [--quick]\n";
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
  const int batch = 8;
  std::cout << "train step, batch " << batch << ", " << threads << " torch threads, median of " << steps
            << " steps (CPU)\n";
  json all = json::array();
  for (const auto& [backbone, size] : cases) {
    const double cpp = cpp_step_s(backbone, size, batch, steps);
    const json py = python_step(backbone, size, batch, steps, threads);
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
    if (tables) {
      const json l = loader_rate(*tables, size, loader_threads);
      row["loader"] = l;
      const double rate = l.at("samples_per_s").get<double>();
      std::printf("  %-9s %3dx%-3d  loader %d threads: %7.1f samples/s = %.1fx the step's %6.1f samples/s\n",
                  backbone.c_str(), size, size, loader_threads, rate, rate / (batch / cpp), batch / cpp);
    }
    all.push_back(row);
  }
  std::cout << json{{"bench", "train"}, {"threads", threads}, {"results", all}}.dump() << "\n";
  return 0;
}
