// raster_bench: milliseconds per input raster on the 43 scene-0103 mini_val tokens, for
// the fast path and the devkit-parity path, value and saturation fades, on 1 thread and
// on all threads; and, when the devkit can be run (../shared/tools/devkit/README.md), the
// devkit's own InputRepresentation on the same tokens in the same run, with the ratio.
//
//   build/bench/raster_bench [--repeats N] [--threads N] [--path fast|parity|both] [--no-devkit]
//       [--devkit-python /usr/bin/python3] [--devkit-sdk DIR/python-sdk]
//
// The devkit is timed by tests/raster/fixtures/devkit_rasters.py --time (which loads the
// tables and maps first and times only make_input_representation).
//
// Bulk mode (issue 20): rasters of a whole split written to disk, as `covernet raster
// --split` writes them (raster::write_raster_batch), on 1 thread, the one-off loading
// apart, and the devkit's make_input_representation + cv2.imwrite per raster in the same
// run (bench/devkit_raster_time.py, after its own loading):
//
//   build/bench/raster_bench --split mini_train [--limit N] [--devkit DIR] [--devkit-sample M] [--repeats R]
//
// DIR is the devkit's python-sdk (or the checkout holding it); without it the devkit rows
// are skipped. The devkit renders M tokens (default 100, every k-th of the split: at
// ~130 ms each all 838 would take two minutes); covernet is timed on all of them and on
// the devkit's M, and the ratios use the same M tokens.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/batch.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "raster_bulk_bench.hpp"

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using covernet::raster::FadeMode;
using covernet::raster::Rasterizer;
using covernet::raster::RasterOptions;

namespace {

using Clock = std::chrono::steady_clock;

// Wall-clock ms per raster of `repeats` passes over `tokens` on `threads` threads: the
// median pass and the fastest (the machine is shared; the median is the figure to quote).
struct Timing {
  double median_ms = 0.0, best_ms = 0.0;
};

Timing ms_per_raster(const Rasterizer& r, const std::vector<std::string>& tokens, int repeats, int threads) {
  std::vector<std::vector<std::uint8_t>> buffers(threads, std::vector<std::uint8_t>(
      static_cast<std::size_t>(r.params().rows()) * r.params().cols() * 3));
  for (int t = 0; t < threads; ++t) r.render_into(tokens[0], buffers[t]);  // warm: maps loaded
  std::vector<double> passes;
  for (int pass = 0; pass < repeats; ++pass) {
    const auto start = Clock::now();
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        for (std::size_t i = static_cast<std::size_t>(t); i < tokens.size(); i += static_cast<std::size_t>(threads)) {
          r.render_into(tokens[i], buffers[t]);
        }
      });
    }
    for (auto& th : pool) th.join();
    passes.push_back(1e3 * std::chrono::duration<double>(Clock::now() - start).count() /
                     static_cast<double>(tokens.size()));
  }
  std::sort(passes.begin(), passes.end());
  return {passes[passes.size() / 2], passes.front()};
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--split") return covernet::bench::bulk_main(argc, argv);
  }
  int repeats = 20, threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool devkit = true;
  std::string paths = "both";  // fast | parity | both
  std::string python = "/usr/bin/python3";
  std::string sdk = "/tmp/raster_devkit/python-sdk";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return covernet::bench::flag_value(argc, argv, i); };
    if (a == "--repeats") repeats = std::max(1, std::atoi(next().c_str()));
    else if (a == "--threads") threads = std::max(1, std::atoi(next().c_str()));
    else if (a == "--no-devkit") devkit = false;
    else if (a == "--path") paths = next();
    else if (a == "--devkit-python") python = next();
    else if (a == "--devkit-sdk") sdk = next();
    else {
      std::fprintf(stderr, "usage: raster_bench [--repeats N] [--threads N] [--path fast|parity|both] [--no-devkit] "
                           "[--devkit-python P] "
                           "[--devkit-sdk DIR]\n"
                           "       raster_bench --split NAME [--limit N] [--devkit DIR] [--devkit-sample M] [--repeats R]\n");
      return 2;
    }
  }
  const fs::path dataroot = covernet::bench::shared_data_dir() / "nuscenes-mini-real";
  if (!fs::exists(dataroot / "v1.0-mini")) {
    std::printf("raster_bench: %s absent, nothing to measure\n", dataroot.c_str());
    return 0;
  }
  const auto tables = ns::Tables::load(dataroot, "v1.0-mini");
  const ns::PredictHelper helper(tables);
  std::vector<std::string> tokens;
  for (const auto& t : ns::load_prediction_split(dataroot, "mini_val").tokens) {
    if (tables.scene[tables.sample[tables.sample_annotation[helper.annotation(t)].sample].scene].name ==
        "scene-0103") {
      tokens.push_back(t);
    }
  }
  std::printf("raster_bench: %zu scene-0103 tokens, %d repeats, 500x500 at 0.1 m/px, 1 s history\n", tokens.size(),
              repeats);
  double parity_1t = 0.0;
  for (bool parity : {false, true}) {
    if ((parity && paths == "fast") || (!parity && paths == "parity")) continue;
    for (FadeMode fade : {FadeMode::kSaturation, FadeMode::kValue}) {
      RasterOptions p;
      p.history_s = 1.0;
      p.fade = fade;
      p.devkit_parity = parity;
      const Rasterizer r(tables, p);
      const int reps = parity ? std::max(3, repeats / 2) : repeats;
      const Timing one = ms_per_raster(r, tokens, reps, 1);
      const Timing all = ms_per_raster(r, tokens, reps, threads);
      if (parity && fade == FadeMode::kValue) parity_1t = one.median_ms;
      std::printf("%-6s %-10s  1 thread: %7.3f ms/raster (best %.3f)   %d threads: %7.3f ms/raster (best %.3f, "
                  "%.0f rasters/s)\n",
                  parity ? "parity" : "fast", std::string(covernet::raster::fade_mode_name(fade)).c_str(),
                  one.median_ms, one.best_ms, threads, all.median_ms, all.best_ms, 1e3 / all.median_ms);
    }
  }
  if (!devkit) return 0;
  const fs::path script = fs::path(COVERNET_SOURCE_DIR) / "tests/raster/fixtures/devkit_rasters.py";
  const fs::path shims = covernet::bench::shared_data_dir().parent_path() / "tools/devkit/shims";
  if (!fs::exists(fs::path(sdk) / "nuscenes")) {
    std::printf("devkit: %s/nuscenes absent (extract the devkit's python-sdk there, see docs/raster.md); skipped\n",
                sdk.c_str());
    return 0;
  }
  std::string cmd = "PYTHONPATH=" + sdk + ":" + shims.string() + " " + python + " " + script.string() +
                    " --dataroot " + dataroot.string() + " --scene scene-0103 --time";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return 0;
  char line[512];
  double devkit_median_ms = -1.0, devkit_mean_ms = -1.0;
  while (std::fgets(line, sizeof line, pipe)) {
    std::sscanf(line, "devkit median_ms %lf mean_ms %lf", &devkit_median_ms, &devkit_mean_ms);
  }
  if (pclose(pipe) != 0 || devkit_median_ms <= 0.0) {
    std::printf("devkit: timing run failed (%s); skipped\n", cmd.c_str());
    return 0;
  }
  std::printf("devkit (same tokens, 1 process): median %.1f ms, mean %.1f ms per raster\n", devkit_median_ms,
              devkit_mean_ms);
  std::printf("ratio devkit median / our parity path median (value, 1 thread): %.0fx\n",
              devkit_median_ms / parity_1t);
  return 0;
}
