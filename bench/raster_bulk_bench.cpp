// raster_bench --split (issue 20): ms per raster written to disk on one thread, after the
// one-off loading, for the fast and parity paths with --format npy and png, through
// raster::write_raster_batch (what `covernet raster --split` runs); the devkit's
// make_input_representation + cv2.imwrite per raster by bench/devkit_raster_time.py in
// the same run; ratios on the same tokens. Figures per raster are sums over the batch
// divided by its size: render, write (PNG encode + file, or the slice's pwrite into the
// .npy) and, apart, the final flush to disk (syncfs / fsync), which the devkit's
// cv2.imwrite does not do.

#include "raster_bulk_bench.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/batch.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet::bench {

namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using Clock = std::chrono::steady_clock;
using raster::RasterFormat;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct Row {
  std::string label;
  double render_ms = 0.0, write_ms = 0.0, sync_ms = 0.0, kib = 0.0;
  double cpu_ms() const { return render_ms + write_ms - sync_ms; }  // render + write, without the final flush
};

int g_repeats = 3;  // passes per figure; the pass with the median render + write is shown

Row time_batch(const std::string& label, const raster::Rasterizer& r, const std::vector<std::string>& tokens,
               RasterFormat format, int png_compression, const fs::path& scratch) {
  const fs::path dir = scratch / "out";
  raster::BatchOptions o;
  o.format = format;
  o.png_compression = png_compression;
  o.threads = 1;
  const double n = static_cast<double>(tokens.size());
  std::vector<Row> passes;
  for (int pass = 0; pass < g_repeats; ++pass) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    const raster::BatchTimes t = raster::write_raster_batch(r, tokens, dir, o);
    passes.push_back({label, 1e3 * t.render_seconds / n, 1e3 * t.write_seconds / n, 1e3 * t.sync_seconds / n,
                      static_cast<double>(t.bytes_written) / 1024.0 / n});
  }
  fs::remove_all(dir);
  std::sort(passes.begin(), passes.end(), [](const Row& a, const Row& b) { return a.cpu_ms() < b.cpu_ms(); });
  return passes[passes.size() / 2];
}

void print_rows(const std::vector<Row>& rows) {
  std::printf("  %-26s %8s %8s %8s %9s %10s\n", "path, format", "render", "write", "r+w", "+sync", "KiB/raster");
  for (const Row& r : rows) {
    std::printf("  %-26s %8.3f %8.3f %8.3f %9.3f %10.1f\n", r.label.c_str(), r.render_ms, r.write_ms - r.sync_ms,
                r.cpu_ms(), r.sync_ms, r.kib);
  }
}

std::vector<Row> time_paths(const raster::Rasterizer& fast, const raster::Rasterizer& parity,
                            const std::vector<std::string>& tokens, const fs::path& scratch) {
  const int level = raster::kDefaultPngCompression;
  const std::string png = "png (level " + std::to_string(level) + ")";
  return {time_batch("fast, npy", fast, tokens, RasterFormat::kNpy, level, scratch),
          time_batch("fast, " + png, fast, tokens, RasterFormat::kPng, level, scratch),
          time_batch("parity, npy", parity, tokens, RasterFormat::kNpy, level, scratch),
          time_batch("parity, " + png, parity, tokens, RasterFormat::kPng, level, scratch)};
}

// The devkit's python-sdk: DIR itself or DIR/python-sdk, whichever holds nuscenes/.
std::string find_sdk(const std::string& dir) {
  if (fs::exists(fs::path(dir) / "nuscenes")) return dir;
  if (fs::exists(fs::path(dir) / "python-sdk/nuscenes")) return (fs::path(dir) / "python-sdk").string();
  return "";
}

}  // namespace

int bulk_main(int argc, char** argv) {
  std::string split_name, devkit;
  std::size_t limit = 0, sample = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return flag_value(argc, argv, i); };
    if (a == "--split") split_name = next();
    else if (a == "--limit") limit = std::strtoul(next().c_str(), nullptr, 10);
    else if (a == "--devkit") devkit = next();
    else if (a == "--repeats") g_repeats = std::max(1, std::atoi(next().c_str()));
    else if (a == "--devkit-sample") sample = std::max<std::size_t>(1, std::strtoul(next().c_str(), nullptr, 10));
    else {
      std::fprintf(stderr, "usage: raster_bench --split NAME [--limit N] [--devkit DIR] [--devkit-sample M] "
                           "[--repeats R]\n");
      return 2;
    }
  }
  const fs::path dataroot = shared_data_dir() / "nuscenes-mini-real";
  if (!fs::exists(dataroot / "v1.0-mini")) {
    std::printf("raster_bench: %s absent, nothing to measure\n", dataroot.c_str());
    return 0;
  }
  auto start = Clock::now();
  const auto tables = ns::Tables::load(dataroot, "v1.0-mini");
  const double tables_s = seconds_since(start);
  std::vector<std::string> tokens = ns::load_prediction_split(dataroot, split_name).tokens;
  const std::size_t all = tokens.size();
  if (limit > 0 && limit < tokens.size()) tokens.resize(limit);
  if (tokens.empty()) {
    std::printf("raster_bench: split %s has no tokens\n", split_name.c_str());
    return 0;
  }
  // The devkit's share: every k-th token, so that it sees every scene the split has.
  const std::size_t stride = (tokens.size() + sample - 1) / sample;
  std::vector<std::string> sampled;
  for (std::size_t i = 0; i < tokens.size(); i += stride) sampled.push_back(tokens[i]);

  raster::RasterOptions p;
  p.fade = raster::FadeMode::kValue;  // the devkit's fade; the cost does not depend on it
  const raster::Rasterizer fast(tables, p);
  p.devkit_parity = true;
  const raster::Rasterizer parity(tables, p);
  start = Clock::now();
  const std::size_t maps = raster::load_maps_of(fast, tables, tokens);
  const double fast_maps_s = seconds_since(start);
  start = Clock::now();
  raster::load_maps_of(parity, tables, tokens);
  const double parity_maps_s = seconds_since(start);

  std::printf("raster_bench --split %s: %zu of %zu tokens, 1 thread, 500x500 at 0.1 m/px, 1 s history, value fade; "
              "median of %d passes\n",
              split_name.c_str(), tokens.size(), all, g_repeats);
  std::printf("one-off loading: tables %.2f s; %zu maps with their indexes %.2f s (fast rasterizer), %.2f s (parity)\n",
              tables_s, maps, fast_maps_s, parity_maps_s);
  const fs::path scratch = fs::temp_directory_path() / ("raster_bench." + std::to_string(::getpid()));
  fs::create_directories(scratch);
  std::printf("\ncovernet, all %zu tokens, ms per raster (write: encode + file, or the slice's pwrite into the .npy; "
              "+sync: the final flush to disk, apart)\n", tokens.size());
  print_rows(time_paths(fast, parity, tokens, scratch));

  std::printf("\nPNG compression levels, fast path, %zu tokens (every %zu-th):\n", sampled.size(), stride);
  std::vector<Row> levels;
  for (int level = 0; level <= 9; ++level) {
    levels.push_back(time_batch("fast, png level " + std::to_string(level), fast, sampled, RasterFormat::kPng, level,
                                scratch));
  }
  print_rows(levels);

  std::printf("\ncovernet on the devkit's %zu tokens (every %zu-th):\n", sampled.size(), stride);
  const std::vector<Row> same = time_paths(fast, parity, sampled, scratch);
  print_rows(same);

  const std::string sdk = devkit.empty() ? "" : find_sdk(devkit);
  if (sdk.empty()) {
    std::printf("\ndevkit: %s; its rows are skipped\n",
                devkit.empty() ? "not given (--devkit DIR: the devkit's python-sdk)"
                               : ("no nuscenes/ in " + devkit + " or " + devkit + "/python-sdk").c_str());
    fs::remove_all(scratch);
    return 0;
  }
  {
    std::ofstream list(scratch / "tokens.txt");
    for (const auto& t : sampled) list << t << '\n';
  }
  fs::create_directories(scratch / "devkit");
  const fs::path script = fs::path(COVERNET_SOURCE_DIR) / "bench/devkit_raster_time.py";
  const fs::path shims = shared_data_dir().parent_path() / "tools/devkit/shims";
  const std::string cmd = "PYTHONPATH=" + sdk + ":" + shims.string() + " /usr/bin/python3 " + script.string() + " " +
                          dataroot.string() + " " + (scratch / "tokens.txt").string() + " " +
                          (scratch / "devkit").string();
  std::printf("\ndevkit: %s\n", cmd.c_str());
  std::fflush(stdout);
  std::string last;
  if (FILE* pipe = popen(cmd.c_str(), "r")) {
    char line[4096];
    while (std::fgets(line, sizeof line, pipe)) last = line;
    if (pclose(pipe) != 0) last.clear();
  }
  fs::remove_all(scratch);
  nlohmann::json d;
  try {
    d = nlohmann::json::parse(last);
  } catch (const std::exception&) {
    std::printf("devkit: the timing run failed (no JSON line); its rows are skipped\n");
    return 1;
  }
  const double devkit_ms = d["total_mean_ms"].get<double>();
  std::printf("devkit, %d tokens: one-off loading %.2f s; per raster (mean) make_input_representation %.1f ms + "
              "cv2.imwrite %.1f ms = %.1f ms (medians %.1f + %.1f)\n",
              d["n"].get<int>(), d["load_s"].get<double>(), d["render_mean_ms"].get<double>(),
              d["write_mean_ms"].get<double>(), devkit_ms, d["render_median_ms"].get<double>(),
              d["write_median_ms"].get<double>());
  std::printf("\nratio devkit (render + cv2.imwrite, %.1f ms) / covernet, same %zu tokens, 1 thread:\n", devkit_ms,
              sampled.size());
  std::printf("  %-26s %12s %8s %16s %8s\n", "path, format", "r+w ms", "ratio", "r+w+sync ms", "ratio");
  for (const Row& r : same) {
    std::printf("  %-26s %12.3f %7.0fx %16.3f %7.0fx\n", r.label.c_str(), r.cpu_ms(), devkit_ms / r.cpu_ms(),
                r.render_ms + r.write_ms, devkit_ms / (r.render_ms + r.write_ms));
  }
  return 0;
}

}  // namespace covernet::bench
