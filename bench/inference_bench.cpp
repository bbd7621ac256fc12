// inference_bench: the C++ inference entry point (train/inference.hpp) per agent, against
// the same model's forward in PyTorch-Python in the same run (bench/inference_step.py:
// the nuScenes devkit's own CoverNet class with --devkit, else the same layers built from
// torchvision), as a deploying engineer would compare them.
//
//   build/bench/inference_bench [--backbones resnet50,resnet18] [--set-size K] [--batches 1,8]
//                               [--repeats N] [--threads T] [--devkit DIR]
// For each backbone: CoverNet over a fixed set of K elements (default 2206, the paper's
// eps = 2 m set) at the paper's 500 x 500 raster, trained for one step on one synthetic
// sample so that a real best.pt exists; InferenceModel::load times the load, then
// predict_batch (top 25 modes, ranked, in the agent frame) runs batch sizes 1 and 8: the
// median of N calls after one warm-up, per agent. Rasters are given (all zeros): drawing
// one is raster_bench's figure (about 0.6 ms on the fast path).

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "covernet/config/kinds.hpp"
#include "covernet/train/inference.hpp"
#include "covernet/train/trainer.hpp"
#include "covernet/trajset/set_io.hpp"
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

std::string fixed(double value, int decimals) {
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%.*f", decimals, value);
  return buf.data();
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// K trajectories at 2 Hz: element k drives at 0.5 (k mod 40) m/s on a curve of curvature
// index k / 40. Their shape does not matter to latency; only K does.
fs::path write_set(const fs::path& dir, std::size_t k) {
  std::vector<float> xy;
  xy.reserve(k * 12 * 2);
  for (std::size_t e = 0; e < k; ++e) {
    const double v = 0.5 * static_cast<double>(e % 40), c = 0.01 * (static_cast<double>(e / 40) - 27.0);
    for (int t = 1; t <= 12; ++t) {
      const double s = 0.5 * t;
      xy.push_back(static_cast<float>(c * v * s * s));
      xy.push_back(static_cast<float>(v * s));
    }
  }
  const fs::path path = dir / ("set_" + std::to_string(k) + ".npy");
  trajset::write_trajectory_set_npy(path, trajset::TrajectorySet(k, 12, std::move(xy)));
  return path;
}

// A best.pt of CoverNet on `backbone`: one SGD step on one synthetic sample.
fs::path trained_checkpoint(const fs::path& dir, const std::string& backbone, const fs::path& set, int threads) {
  train::TrainConfig c;
  c.model.kind = config::ModelKind::kCoverNet;
  c.model.backbone = *config::parse<config::Backbone>(backbone);
  c.model.trajectory_set = set;
  c.model.input_rows = c.raster.rows();
  c.model.input_cols = c.raster.cols();
  c.batch_size = 1;
  c.epochs = 1;
  c.threads = threads;
  c.loader_threads = 1;
  data::AgentSample s;
  s.instance_token = std::string(32, 'a');
  s.sample_token = std::string(32, 'b');
  s.category = "vehicle.car";
  s.rotation = {1.0, 0.0, 0.0, 0.0};
  s.speed_mps = 5.0;
  for (int t = 1; t <= 12; ++t) s.future_agent.push_back({0.0, 2.5 * t});
  s.future_global = s.future_agent;
  train::TrainInputs in;
  in.train_samples = {s};
  in.render = [](const data::AgentSample&, std::span<std::uint8_t>) {};  // all zeros
  in.rows = c.raster.rows();
  in.cols = c.raster.cols();
  train::RunOptions options;
  options.show_progress = false;
  const fs::path run = dir / ("run_" + backbone);
  fs::remove_all(run);
  return train::train_on(c, in, run, options).best_checkpoint;
}

// The Python side, or a null json with the reason on stderr.
json python_forward(const std::string& backbone, int size, std::size_t k, int batch, int repeats, int threads,
                    const std::string& devkit, bool kept_memory) {
  const std::string script = std::string(COVERNET_SOURCE_DIR) + "/bench/inference_step.py";
  // The devkit imports pyquaternion; ../shared/tools/devkit/shims stands in for it (next
  // to the shared data, or next to the source tree when the build was not told where).
  const fs::path shared = std::string(COVERNET_SHARED_DATA).empty()
                              ? fs::path(COVERNET_SOURCE_DIR).parent_path() / "shared/data"
                              : fs::path(COVERNET_SHARED_DATA);
  const fs::path shims = shared.parent_path() / "tools/devkit/shims";
  std::string cmd = bench::same_malloc_prefix(kept_memory) +
                    (devkit.empty() ? "" : "PYTHONPATH='" + devkit + ":" + shims.string() + "' ") +
                    bench::debian_python() + " " + script + " " + backbone + " " + std::to_string(size) + " " +
                    std::to_string(k) + " " + std::to_string(batch) + " " + std::to_string(repeats) + " " +
                    std::to_string(threads);
  if (!devkit.empty()) cmd += " '" + devkit + "'";
  cmd += " 2>/dev/null";
  return bench::run_python_json(
      cmd, "inference_bench", "python3-torch, python3-torchvision; with --devkit, the devkit's python-sdk");
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured
  std::vector<std::string> backbones = {"resnet50", "resnet18"};
  std::vector<int> batches = {1, 8};
  std::size_t set_size = 2206;
  int repeats = 5, threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::string devkit;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--backbones" && i + 1 < argc) backbones = split_list(argv[++i]);
    else if (a == "--batches" && i + 1 < argc) {
      batches.clear();
      for (const auto& b : split_list(argv[++i])) batches.push_back(std::stoi(b));
    } else if (a == "--set-size" && i + 1 < argc) set_size = std::stoul(argv[++i]);
    else if (a == "--repeats" && i + 1 < argc) repeats = std::stoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) threads = std::stoi(argv[++i]);
    else if (a == "--devkit" && i + 1 < argc) devkit = argv[++i];
    else {
      std::cerr << "usage: inference_bench [--backbones resnet50,resnet18] [--set-size K] [--batches 1,8] "
                   "[--repeats N] [--threads T] [--devkit DIR]\n";
      return 2;
    }
  }
  if (!devkit.empty() && fs::exists(fs::path(devkit) / "python-sdk")) devkit = (fs::path(devkit) / "python-sdk").string();
  train::set_compute_threads(threads);
  // As the covernet CLI runs (core/tensor_memory.hpp); the Python side gets the same.
  const bool kept_memory = core::keep_freed_tensor_memory_unless_environment_tunes_malloc(std::getenv);
  const fs::path dir = fs::temp_directory_path() / ("covernet_inference_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path set = write_set(dir, set_size);
  std::printf("inference_bench: CoverNet, fixed set of %zu, 500 x 500 raster, top 25 modes, %d threads\n", set_size,
              threads);
  std::printf("%-9s %5s %10s %14s %14s %8s\n", "backbone", "batch", "load s", "C++ ms/agent", "Python ms/agent",
              "ratio");
  json results = json::array();
  for (const auto& backbone : backbones) {
    const fs::path checkpoint = trained_checkpoint(dir, backbone, set, threads);
    const auto t_load = Clock::now();
    const train::InferenceModel model = train::InferenceModel::load(checkpoint, "cpu");
    const double load_s = seconds_since(t_load);
    const std::vector<std::uint8_t> raster(static_cast<std::size_t>(model.rows()) * model.cols() * 3, 0);
    for (int batch : batches) {
      data::ModelKinematics state;
      state.speed_mps = 5.0f;
      state.speed_valid = 1.0f;
      const std::vector<train::AgentInput> agents(static_cast<std::size_t>(batch), {raster, state});
      model.predict_batch(agents);  // warm-up
      std::vector<double> times;
      for (int r = 0; r < repeats; ++r) {
        const auto t0 = Clock::now();
        const auto out = model.predict_batch(agents);
        times.push_back(seconds_since(t0));
        if (out.size() != agents.size() || out.front().modes.size() != 25) {
          std::cerr << "inference_bench: unexpected output\n";
          return 1;
        }
      }
      const double cpp_ms = median(times) * 1e3 / batch;
      const json py = python_forward(backbone, model.rows(), set_size, batch, repeats, threads, devkit, kept_memory);
      const double py_ms = py.is_null() ? 0.0 : py.at("seconds").get<double>() * 1e3 / batch;
      std::printf("%-9s %5d %10.2f %14.1f %14s %8s\n", backbone.c_str(), batch, load_s, cpp_ms,
                  py.is_null() ? "-" : fixed(py_ms, 1).c_str(), py.is_null() ? "-" : (fixed(py_ms / cpp_ms, 2) + "x").c_str());
      results.push_back({{"backbone", backbone},
                         {"batch", batch},
                         {"load_seconds", load_s},
                         {"cpp_ms_per_agent", cpp_ms},
                         {"python_ms_per_agent", py.is_null() ? json(nullptr) : json(py_ms)},
                         {"python_model", py.is_null() ? json(nullptr) : py.at("model")}});
    }
  }
  std::printf("%s\n", json({{"set_size", set_size}, {"threads", threads}, {"results", results}}).dump().c_str());
  fs::remove_all(dir);
  return 0;
}
