// `covernet raster`: the CoverNet input raster of one agent token as a PNG (or .npy), or
// of every token of a prediction split into a folder (<token>.png each, or one
// rasters.npy with tokens.txt; raster/batch.hpp), on N threads. Flags map onto
// raster::RasterOptions and raster::BatchOptions; the last stdout line is a JSON summary
// with the one-off loading, render and write times apart.

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/mapped_npy.hpp"
#include "covernet/raster/batch.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet::cli {

namespace {

namespace ns = covernet::data::nuscenes;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RasterArgs {
  std::string dataroot, version = "v1.0-mini", token, out, split, out_dir, fade = "saturation", format = "png";
  double history_s = 1.0;
  double resolution_m_per_px = 0.1, ahead_m = 40.0, behind_m = 10.0, left_m = 25.0, right_m = 25.0;
  bool devkit_parity = false, quiet = false;
  int threads = 0;  // 0: all hardware threads
  int png_compression = raster::kDefaultPngCompression;
};

raster::RasterOptions params_of(const RasterArgs& a) {
  const auto fade = raster::parse_fade_mode(a.fade);
  if (!fade) throw InputError("--fade '" + a.fade + "': expected value or saturation");
  raster::RasterOptions p;
  p.fade = *fade;
  p.history_s = a.history_s;
  p.devkit_parity = a.devkit_parity;
  p.resolution_m_per_px = a.resolution_m_per_px;
  p.ahead_m = a.ahead_m;
  p.behind_m = a.behind_m;
  p.left_m = a.left_m;
  p.right_m = a.right_m;
  if (const std::string why = p.validate(); !why.empty()) throw InputError("raster parameters: " + why);
  return p;
}

nlohmann::json params_json(const raster::RasterOptions& p) {
  return {{"fade", std::string(raster::fade_mode_name(p.fade))},
          {"history_s", p.history_s},
          {"devkit_parity", p.devkit_parity},
          {"rows", p.rows()},
          {"cols", p.cols()},
          {"resolution_m", p.resolution_m_per_px}};
}

// The single-token npy: an (rows, cols, 3) array, the layout of one slice of a batch's.
void write_single_npy(const fs::path& path, const raster::Image& image) {
  io::MappedNpyWriter npy(path, "|u1", 1,
                          {static_cast<std::size_t>(image.rows), static_cast<std::size_t>(image.cols), 3});
  const std::size_t row = static_cast<std::size_t>(image.cols) * 3;
  for (int r = 0; r < image.rows; ++r) std::memcpy(npy.slice(r).data(), image.rgb.data() + r * row, row);
  npy.commit();
}

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

int run_raster(const RasterArgs& a) {
  const bool single = !a.token.empty();
  if (single == !a.split.empty()) throw InputError("raster: give either --token with --out or --split with --out-dir");
  if (single && a.out.empty()) throw InputError("raster --token: --out FILE.png is required");
  if (!single && a.out_dir.empty()) throw InputError("raster --split: --out-dir DIR is required");
  if (a.threads < 0) throw InputError("--threads " + std::to_string(a.threads) + ": must be >= 0 (0: all cores)");
  const auto format = raster::parse_raster_format(a.format);
  if (!format) throw InputError("--format '" + a.format + "': expected png or npy");
  if (const std::string why = raster::png_compression_problem(a.png_compression); !why.empty()) {
    throw InputError("--png-compression " + std::to_string(a.png_compression) + ": " + why);
  }
  const raster::RasterOptions params = params_of(a);
  if (single) check_output_path(a.out, "--out");

  // The one-off loading: tables, the split, and (first render of a token per map) the
  // maps with their indexes. Timed apart, as the devkit's loading is.
  const auto start = Clock::now();
  ns::LoadOptions load;
  load.show_progress = !a.quiet;
  const ns::Tables tables = ns::Tables::load(a.dataroot, a.version, load);
  const raster::Rasterizer rasterizer(tables, params);
  nlohmann::json summary = {{"command", "raster"}, {"format", a.format}};
  if (a.format == "png") summary["png_compression"] = a.png_compression;

  if (single) {
    raster::load_maps_of(rasterizer, tables, {a.token});
    const double load_s = seconds_since(start);
    const auto render_start = Clock::now();
    const raster::Image image = rasterizer.render(a.token);
    const double render_s = seconds_since(render_start);
    const auto write_start = Clock::now();
    if (*format == raster::RasterFormat::kPng) {
      raster::write_png(a.out, image, a.png_compression);
    } else {
      write_single_npy(a.out, image);
    }
    summary.update({{"token", a.token}, {"out", a.out}, {"count", 1}, {"load_seconds", load_s},
                    {"render_seconds", render_s}, {"write_seconds", seconds_since(write_start)},
                    {"seconds", seconds_since(start)}});
    summary.update(params_json(params));
    print_summary(summary);
    return 0;
  }

  const ns::PredictionSplit split = ns::load_prediction_split(a.dataroot, a.split);
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec || !fs::is_directory(a.out_dir)) {
    throw InputError(located(a.out_dir, "--out-dir: cannot create the folder" + (ec ? ": " + ec.message() : "")));
  }
  // File names first: a token that cannot be a file name fails before any work.
  if (*format == raster::RasterFormat::kPng) raster::png_paths(a.out_dir, split.tokens, "split " + a.split);
  const std::size_t maps = raster::load_maps_of(rasterizer, tables, split.tokens);
  const double load_s = seconds_since(start);

  raster::BatchOptions batch;
  batch.format = *format;
  batch.png_compression = a.png_compression;
  batch.threads = std::max(
      1, std::min<int>(a.threads > 0 ? a.threads : static_cast<int>(std::thread::hardware_concurrency()),
                       static_cast<int>(std::max<std::size_t>(1, split.tokens.size()))));
  Progress progress("raster " + a.split, split.tokens.size(), !a.quiet);
  batch.on_progress = [&progress](std::size_t done) { progress.update(done); };
  const raster::BatchTimes t = raster::write_raster_batch(rasterizer, split.tokens, a.out_dir, batch);
  progress.finish();
  summary.update({{"split", a.split},
                  {"out_dir", a.out_dir},
                  {"count", split.tokens.size()},
                  {"threads", t.threads},
                  {"maps", maps},
                  {"load_seconds", load_s},
                  {"render_seconds", t.render_seconds},
                  {"write_seconds", t.write_seconds},
                  {"sync_seconds", t.sync_seconds},
                  {"batch_seconds", t.wall_seconds},
                  {"bytes_written", t.bytes_written},
                  {"rasters_per_second", t.wall_seconds > 0 ? split.tokens.size() / t.wall_seconds : 0.0},
                  {"seconds", seconds_since(start)}});
  if (*format == raster::RasterFormat::kNpy) {
    summary["npy"] = (fs::path(a.out_dir) / raster::kNpyRastersFile).string();
    summary["tokens_file"] = (fs::path(a.out_dir) / raster::kNpyTokensFile).string();
  }
  summary.update(params_json(params));
  print_summary(summary);
  return 0;
}

}  // namespace

void add_raster_commands(CLI::App& app, Action& action) {
  auto args = std::make_shared<RasterArgs>();
  CLI::App* c = app.add_subcommand(
      "raster", "CoverNet input rasters (map layers + agents with faded history) as PNG or .npy: one token or a split");
  c->add_option("--dataroot", args->dataroot, "nuScenes dataroot (holds VERSION/ and maps/)")->required();
  c->add_option("--version", args->version, "Table version folder, e.g. v1.0-mini, v1.0-trainval")
      ->capture_default_str();
  c->add_option("--token", args->token, "One agent token <instance>_<sample> (with --out)");
  c->add_option("--out", args->out, "Output file for --token (PNG, or with --format npy an (H, W, 3) .npy)");
  c->add_option("--split", args->split, "A prediction split (mini_val, train, ..., or a splits.json name)");
  c->add_option("--out-dir", args->out_dir,
                "Output folder for --split: <token>.png each, or rasters.npy + tokens.txt (created if missing)");
  c->add_option("--format", args->format,
                "png: a PNG per raster | npy: one [N, H, W, 3] uint8 rasters.npy (np.load(mmap_mode='r')) "
                "with tokens.txt")
      ->capture_default_str();
  c->add_option("--png-compression", args->png_compression,
                "PNG compression 0..9: 0 none, 1 fastest (runs, the default), 2..9 zlib levels (smaller, slower)")
      ->capture_default_str();
  c->add_option("--fade", args->fade, "History fade: saturation (the paper) | value (the devkit)")
      ->capture_default_str();
  c->add_option("--history-s", args->history_s, "Seconds of faded history")->capture_default_str();
  c->add_flag("--devkit-parity", args->devkit_parity,
              "Repeat the devkit's steps (its 800 px canvas, rotated agent layer): its pixels exactly");
  c->add_option("--resolution-m", args->resolution_m_per_px, "Metres per pixel")->capture_default_str();
  c->add_option("--meters-ahead", args->ahead_m, "Metres ahead of the agent")->capture_default_str();
  c->add_option("--meters-behind", args->behind_m, "Metres behind")->capture_default_str();
  c->add_option("--meters-left", args->left_m, "Metres to the left")->capture_default_str();
  c->add_option("--meters-right", args->right_m, "Metres to the right")->capture_default_str();
  c->add_option("--threads", args->threads, "Threads for --split (0: all cores)")->capture_default_str();
  c->add_flag("--quiet", args->quiet, "No progress on stderr");
  c->callback([&action, args] { action = [args] { return run_raster(*args); }; });
}

}  // namespace covernet::cli
