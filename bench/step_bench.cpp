// step_bench: one training step of CoverNet on a device (paper §4.3: ResNet-50 on 500 x 500
// rasters, batch 64, a fixed set; SGD momentum 0.9, lr 1e-4), in libtorch C++ with
// covernet's own model, loss and autocast (train/device.hpp), against the same network and
// step in PyTorch-Python (bench/step_bench.py), run in the same process tree on the same
// device, one after the other. Prints a table and, last, one JSON line.
//
//   build/bench/step_bench [--device cpu|cuda|cuda:N] [--backbone resnet50] [--size 500]
//       [--batch 64] [--precision none|bf16|fp16] [--set-size 415] [--steps 20] [--warmup 5]
//       [--channels-last] [--python PYTHON] [--no-python]
//
// Timing: the median over --steps steps after --warmup, each step ended by a device
// synchronisation (torch::cuda::synchronize), so that queued kernels are counted.
// The inputs are random tensors already on the device: this times the step, not the loader
// (train_bench and the trainer's loader_wait_s do that).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <torch/cuda.h>

#include "covernet/io/npy.hpp"
#include "covernet/model/trajectory_model.hpp"
#include "covernet/train/device.hpp"
#include "python_side.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
namespace fs = std::filesystem;
using namespace covernet;

struct Args {
  std::string device = "cpu", backbone = "resnet50", precision = "bf16", python = "python3";
  int size = 500, batch = 64, set_size = 415, steps = 20, warmup = 5;
  bool channels_last = false, run_python = true;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A fixed set of `k` smooth random trajectories (12 points at 2 Hz), the set's file for
// the model config; the Python side reads the same file.
fs::path write_random_set(int k, const fs::path& dir) {
  torch::manual_seed(7);
  const auto t = torch::arange(1, 13, torch::kFloat32).mul(0.5);                  // seconds
  const auto speed = torch::rand({k, 1}) * 15.0;                                  // m/s
  const auto curve = (torch::rand({k, 1}) - 0.5) * 0.2;                           // 1/m
  const auto s = speed * t;                                                       // [k, 12]
  const auto xy = torch::stack({0.5 * curve * s * s, s}, 2).contiguous();         // [k, 12, 2]
  const fs::path path = dir / "step_bench_set.npy";
  std::vector<float> values(xy.data_ptr<float>(), xy.data_ptr<float>() + xy.numel());
  io::write_npy(path, {static_cast<std::size_t>(k), 12, 2}, values);
  return path;
}

json cpp_step(const Args& a, const fs::path& set_path) {
  const torch::Device device = train::resolve_device(a.device, "--device");
  const auto precision = *config::parse<config::MixedPrecision>(a.precision);
  train::check_speed_options(precision, device);
  model::ModelConfig config;
  config.kind = config::ModelKind::kCoverNet;
  config.backbone = *config::parse<config::Backbone>(a.backbone);
  config.input_rows = config.input_cols = a.size;
  config.trajectory_set = set_path;
  torch::manual_seed(0);
  auto net = model::make_model(config);
  net->to(device);
  if (a.channels_last) train::to_channels_last(*net);
  net->train();
  torch::optim::SGD optimizer(net->parameters(), torch::optim::SGDOptions(1e-4).momentum(0.9).weight_decay(5e-4));
  auto images = torch::rand({a.batch, 3, a.size, a.size}).to(device);
  if (a.channels_last) images = images.contiguous(torch::MemoryFormat::ChannelsLast);
  const auto state = torch::cat({torch::rand({a.batch, 3}), torch::ones({a.batch, 3})}, 1).to(device);
  const auto future = (torch::rand({a.batch, config.horizon_points, 2}) * 20.0).to(device);
  const bool cuda = device.is_cuda();
  train::LossScaler scaler;
  auto step = [&] {
    optimizer.zero_grad();
    torch::Tensor loss;
    {
      train::AutocastScope autocast(device, precision);
      const auto out = net->forward(images, state);
      loss = net->loss(out, state, future);
    }
    loss = loss.to(torch::kFloat32);
    if (precision == config::MixedPrecision::kFp16) {
      (loss * scaler.scale()).backward();
      const bool finite = scaler.unscale(net->parameters());
      if (finite) optimizer.step();
      scaler.update(finite);
    } else {
      loss.backward();
      optimizer.step();
    }
    if (cuda) torch::cuda::synchronize();
  };
  for (int i = 0; i < a.warmup; ++i) step();
  std::vector<double> times;
  for (int i = 0; i < a.steps; ++i) {
    const auto t0 = Clock::now();
    step();
    times.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
  }
  const double s = median(times);
  return {{"median_step_s", s}, {"samples_per_s", a.batch / s}, {"device", device.str()}};
}

// The Python side's JSON line, or null with the reason on stderr.
json python_step(const Args& a, const fs::path& set_path, bool kept_memory) {
  const std::string script = std::string(COVERNET_SOURCE_DIR) + "/bench/step_bench.py";
  const std::string cmd = bench::same_malloc_prefix(kept_memory) + a.python + " " + script + " --device " + a.device +
                          " --backbone " + a.backbone + " --size " + std::to_string(a.size) + " --batch " +
                          std::to_string(a.batch) +
                          " --precision " + a.precision + " --set " + set_path.string() + " --steps " +
                          std::to_string(a.steps) + " --warmup " + std::to_string(a.warmup) +
                          (a.channels_last ? " --channels-last" : "");
  return bench::run_python_json(cmd, "step_bench", cmd);
}

int usage() {
  std::cerr << "usage: step_bench [--device D] [--backbone B] [--size PX] [--batch N] [--precision none|bf16|fp16]\n"
               "                  [--set-size K] [--steps N] [--warmup N] [--channels-last] [--python PY] [--no-python]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    const bool has = i + 1 < argc;
    if (f == "--device" && has) a.device = argv[++i];
    else if (f == "--backbone" && has) a.backbone = argv[++i];
    else if (f == "--size" && has) a.size = std::stoi(argv[++i]);
    else if (f == "--batch" && has) a.batch = std::stoi(argv[++i]);
    else if (f == "--precision" && has) a.precision = argv[++i];
    else if (f == "--set-size" && has) a.set_size = std::stoi(argv[++i]);
    else if (f == "--steps" && has) a.steps = std::stoi(argv[++i]);
    else if (f == "--warmup" && has) a.warmup = std::stoi(argv[++i]);
    else if (f == "--python" && has) a.python = argv[++i];
    else if (f == "--channels-last") a.channels_last = true;
    else if (f == "--no-python") a.run_python = false;
    else return usage();
  }
  if (a.size < 32 || a.batch < 1 || a.set_size < 2 || a.steps < 1 || a.warmup < 0) return usage();
  if (!config::parse<config::MixedPrecision>(a.precision) || !config::parse<config::Backbone>(a.backbone)) return usage();
  // As the covernet CLI runs (core/tensor_memory.hpp); the Python side gets the same.
  const bool kept_memory = core::keep_freed_tensor_memory_unless_environment_tunes_malloc(std::getenv);
  const fs::path dir = fs::temp_directory_path();
  const fs::path set_path = write_random_set(a.set_size, dir);
  std::printf("CoverNet train step: %s at %dx%d, batch %d, set of %d, %s%s, on %s; median of %d steps after %d\n",
              a.backbone.c_str(), a.size, a.size, a.batch, a.set_size, a.precision.c_str(),
              a.channels_last ? ", channels_last" : "", a.device.c_str(), a.steps, a.warmup);
  std::fflush(stdout);
  const json cpp = cpp_step(a, set_path);
  std::printf("  C++ libtorch     %8.4f s/step  %8.1f samples/s\n", cpp.at("median_step_s").get<double>(),
              cpp.at("samples_per_s").get<double>());
  std::fflush(stdout);
  json result = {{"bench", "step"}, {"device", a.device}, {"backbone", a.backbone}, {"size", a.size},
                 {"batch", a.batch}, {"precision", a.precision}, {"set_size", a.set_size},
                 {"channels_last", a.channels_last}, {"steps", a.steps}, {"cpp", cpp}};
  if (a.run_python) {
    const json py = python_step(a, set_path, kept_memory);
    if (!py.is_null()) {
      const double p = py.at("median_step_s").get<double>();
      std::printf("  PyTorch-Python   %8.4f s/step  %8.1f samples/s   C++ time / Python time %.3f\n", p,
                  a.batch / p, cpp.at("median_step_s").get<double>() / p);
      result["python"] = py;
      result["cpp_over_python"] = cpp.at("median_step_s").get<double>() / p;
    }
  }
  fs::remove(set_path);
  std::cout << result.dump() << "\n";
  return 0;
}
