// `covernet raster`: the CoverNet input raster of one agent token as a PNG, or of every
// token of a prediction split into a folder (<token>.png each, on N threads). Flags map
// onto raster::RasterOptions; the last stdout line is a JSON summary.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet::cli {

namespace {

namespace ns = covernet::data::nuscenes;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RasterArgs {
  std::string dataroot, version = "v1.0-mini", token, out, split, out_dir, fade = "saturation";
  double history_s = 1.0;
  double resolution_m_per_px = 0.1, ahead_m = 40.0, behind_m = 10.0, left_m = 25.0, right_m = 25.0;
  bool devkit_parity = false, quiet = false;
  int threads = 0;  // 0: all hardware threads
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

int run_raster(const RasterArgs& a) {
  const bool single = !a.token.empty();
  if (single == !a.split.empty()) throw InputError("raster: give either --token with --out or --split with --out-dir");
  if (single && a.out.empty()) throw InputError("raster --token: --out FILE.png is required");
  if (!single && a.out_dir.empty()) throw InputError("raster --split: --out-dir DIR is required");
  if (a.threads < 0) throw InputError("--threads " + std::to_string(a.threads) + ": must be >= 0 (0: all cores)");
  const raster::RasterOptions params = params_of(a);
  if (single) check_output_path(a.out, "--out");

  const auto start = Clock::now();
  ns::LoadOptions load;
  load.show_progress = !a.quiet;
  const ns::Tables tables = ns::Tables::load(a.dataroot, a.version, load);
  const raster::Rasterizer rasterizer(tables, params);

  if (single) {
    raster::write_png(a.out, rasterizer.render(a.token));
    nlohmann::json summary = {{"command", "raster"}, {"token", a.token}, {"out", a.out}, {"count", 1},
                              {"seconds", std::chrono::duration<double>(Clock::now() - start).count()}};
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
  std::vector<fs::path> paths;
  paths.reserve(split.tokens.size());
  for (const auto& t : split.tokens) {
    paths.push_back(fs::path(a.out_dir) / (safe_file_stem(t, "token", "split " + a.split) + ".png"));
  }
  const int threads = std::max(
      1, std::min<int>(a.threads > 0 ? a.threads : static_cast<int>(std::thread::hardware_concurrency()),
                       static_cast<int>(std::max<std::size_t>(1, split.tokens.size()))));
  const auto render_start = Clock::now();
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      raster::Image image;
      image.rows = params.rows();
      image.cols = params.cols();
      image.rgb.resize(static_cast<std::size_t>(image.rows) * image.cols * 3);
      for (std::size_t i = next++; i < split.tokens.size() && !failed; i = next++) {
        try {
          rasterizer.render_into(split.tokens[i], image.rgb);
          raster::write_png(paths[i], image);
        } catch (...) {
          std::lock_guard lock(error_mutex);
          if (!error) error = std::current_exception();
          failed = true;
        }
        ++done;
      }
    });
  }
  {
    Progress progress("raster " + a.split, split.tokens.size(), !a.quiet);
    while (done < split.tokens.size() && !failed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      progress.update(done);
    }
    for (auto& th : pool) th.join();
    if (!failed) progress.update(done);
  }
  if (error) std::rethrow_exception(error);
  const double render_s = std::chrono::duration<double>(Clock::now() - render_start).count();
  nlohmann::json summary = {{"command", "raster"},
                            {"split", a.split},
                            {"out_dir", a.out_dir},
                            {"count", split.tokens.size()},
                            {"threads", threads},
                            {"render_seconds", render_s},
                            {"rasters_per_second", render_s > 0 ? split.tokens.size() / render_s : 0.0},
                            {"seconds", std::chrono::duration<double>(Clock::now() - start).count()}};
  summary.update(params_json(params));
  print_summary(summary);
  return 0;
}

}  // namespace

void add_raster_commands(CLI::App& app, Action& action) {
  auto args = std::make_shared<RasterArgs>();
  CLI::App* c = app.add_subcommand(
      "raster", "CoverNet input rasters (map layers + agents with faded history) as PNG: one token or a split");
  c->add_option("--dataroot", args->dataroot, "nuScenes dataroot (holds VERSION/ and maps/)")->required();
  c->add_option("--version", args->version, "Table version folder, e.g. v1.0-mini, v1.0-trainval")
      ->capture_default_str();
  c->add_option("--token", args->token, "One agent token <instance>_<sample> (with --out)");
  c->add_option("--out", args->out, "Output PNG for --token");
  c->add_option("--split", args->split, "A prediction split (mini_val, train, ..., or a splits.json name)");
  c->add_option("--out-dir", args->out_dir, "Output folder for --split: <token>.png each (created if missing)");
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
