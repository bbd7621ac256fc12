// augment_bench: what the training augmentation (train/augmentation.hpp) costs per sample
// next to the raster it changes: milliseconds per 500 x 500 raster for render_into (fast
// path, the default raster) and for warp_raster (the rigid transform, nearest neighbour),
// on one thread, on the nuScenes mini (../shared) mini_train samples.
//
//   build/bench/augment_bench [--samples N] [--repeats R] [--mini DIR]
//
// DIR: the nuScenes mini dataroot (default $COVERNET_SHARED_DATA/nuscenes-mini-real, else
// the build's COVERNET_SHARED_DATA).
//
// Prints one JSON line: render_ms, warp_ms (medians over the samples of the best of R
// repeats each), their ratio, and the draws used (10 degrees, 0.5 m lateral, 1 m ahead).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "covernet/train/augmentation.hpp"
#include "covernet/train/loader.hpp"

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
using namespace covernet;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 64, repeats = 3;
  const char* env = std::getenv("COVERNET_SHARED_DATA");
  fs::path mini = fs::path(env != nullptr ? env : COVERNET_SHARED_DATA) / "nuscenes-mini-real";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc) samples = std::stoi(argv[++i]);
    else if (a == "--repeats" && i + 1 < argc) repeats = std::stoi(argv[++i]);
    else if (a == "--mini" && i + 1 < argc) mini = argv[++i];
    else {
      std::cerr << "usage: augment_bench [--samples N] [--repeats R] [--mini DIR]\n";
      return 2;
    }
  }
  if (!fs::exists(mini / "v1.0-mini")) {
    std::cerr << "augment_bench: " << mini << " absent\n";
    return 1;
  }
  // One thread: the loader's workers each warp their own samples.
  cv::setNumThreads(1);
  const auto tables = data::nuscenes::Tables::load(mini, "v1.0-mini");
  const raster::RasterOptions params;  // 500 x 500 at 0.1 m/px
  const train::SplitSamples split = train::load_split_samples(tables, "mini_train", 12, samples);
  const raster::Rasterizer rasterizer(tables, params);
  const train::RasterGeometry g = train::raster_geometry(params);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(g.rows) * g.cols * 3), out(rgb.size());
  rasterizer.render_into(split.samples.front().token(), rgb);  // warm: the map index is built on first use

  config::AugmentationConfig options;
  options.max_rotation_deg = 10;
  options.max_shift_lateral_m = 0.5;
  options.max_shift_longitudinal_m = 1.0;
  std::vector<double> render_ms, warp_ms;
  for (std::size_t i = 0; i < split.samples.size(); ++i) {
    const data::AgentSample& s = split.samples[i];
    double best_render = 1e300, best_warp = 1e300;
    train::SampleAugmentation draw = train::draw_augmentation(options, 0, 0, i);
    if (!draw.moves()) draw.rotation_rad = 0.1;  // always a real warp
    for (int r = 0; r < repeats; ++r) {
      auto t0 = Clock::now();
      rasterizer.render_into(s.token(), rgb);
      best_render = std::min(best_render, ms_since(t0));
      t0 = Clock::now();
      train::warp_raster(rgb, out, g, draw);
      best_warp = std::min(best_warp, ms_since(t0));
    }
    render_ms.push_back(best_render);
    warp_ms.push_back(best_warp);
  }
  const double render = median(render_ms), warp = median(warp_ms);
  nlohmann::json line = {{"size", g.rows},
                         {"samples", split.samples.size()},
                         {"render_ms", render},
                         {"warp_ms", warp},
                         {"warp_over_render", warp / std::max(render, 1e-9)},
                         {"max_rotation_deg", options.max_rotation_deg},
                         {"max_shift_lateral_m", options.max_shift_lateral_m},
                         {"max_shift_longitudinal_m", options.max_shift_longitudinal_m}};
  std::cout << line.dump() << "\n";
  return 0;
}
