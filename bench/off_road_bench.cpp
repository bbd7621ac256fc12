// off_road_bench: how exact and how fast the devkit's OffRoadRate is here.
//
// On the 25-mode mini_val submission whose 1,525 modes sit on the edge of the drivable
// area (tests/eval/fixtures/offroad_edges_mini_val.json, made by the devkit), in one run:
//  - covernet's exact tiled mask (what `covernet evaluate` uses) and the polygon test it
//    replaced: map load seconds, seconds per mode (cold: tiles rendered as needed; warm:
//    a second pass), tiles rendered, the cache's size, and how many modes each judges
//    differently from the devkit;
//  - with --devkit DIR, the devkit itself in a child process (bench/devkit_off_road.py):
//    mask building, seconds per mode, peak RSS, and its verdicts compared with ours live
//    (not only with the stored ones).
// A plain program printing figures, like trajset_bench.
//
// Usage: off_road_bench [--devkit DIR]   (DIR: the devkit's python-sdk folder)

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "covernet/eval/off_road.hpp"
#include "covernet/eval/polygon_drivable_area.hpp"
#include "covernet/eval/tiled_drivable_area.hpp"
#include "covernet/io/atomic_file.hpp"

namespace fs = std::filesystem;
namespace ev = covernet::eval;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

struct Mode {
  std::string map;
  covernet::predict::Trajectory points;
  bool devkit_off = false;
};

std::vector<Mode> read_modes(const fs::path& fixture) {
  const auto j = nlohmann::json::parse(covernet::io::read_file(fixture));
  std::vector<Mode> modes;
  for (const auto& p : j.at("predictions")) {
    std::size_t k = 0;
    const auto& verdicts = p.at("off_road");
    for (const auto& q : p.at("points")) {
      modes.push_back({p.at("map"), covernet::predict::Trajectory(12, {q.at(0).get<double>(), q.at(1).get<double>()}),
                       verdicts.at(k++).get<bool>()});
    }
    for (const auto& path : p.at("paths")) {
      Mode m{p.at("map"), {}, verdicts.at(k++).get<bool>()};
      for (const auto& q : path) m.points.push_back({q.at(0).get<double>(), q.at(1).get<double>()});
      modes.push_back(std::move(m));
    }
  }
  return modes;
}

struct Pass {
  double seconds = 0;
  std::size_t disagree = 0;
  std::vector<bool> verdicts;
};

template <class Area>
Pass judge(const std::vector<Mode>& modes, const std::map<std::string, std::unique_ptr<Area>>& areas) {
  Pass p;
  const auto t = Clock::now();
  for (const Mode& m : modes) {
    const bool off = ev::mode_off_road(m.points, *areas.at(m.map));
    p.verdicts.push_back(off);
    p.disagree += off != m.devkit_off;
  }
  p.seconds = since(t);
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string devkit;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--devkit" && i + 1 < argc) {
      devkit = argv[++i];
    } else {
      std::fprintf(stderr, "usage: off_road_bench [--devkit DIR]\n");
      return 2;
    }
  }
  const fs::path dataroot = fs::path(COVERNET_SHARED_DATA) / "nuscenes-mini-real";
  const fs::path fixture = fs::path(COVERNET_SOURCE_DIR) / "tests/eval/fixtures/offroad_edges_mini_val.json";
  if (!fs::exists(dataroot / "maps/expansion")) {
    std::fprintf(stderr, "off_road_bench: %s not found (the shared nuScenes mini dataroot)\n", dataroot.c_str());
    return 1;
  }
  const std::vector<Mode> modes = read_modes(fixture);
  std::size_t devkit_off = 0;
  for (const Mode& m : modes) devkit_off += m.devkit_off;
  std::printf("off_road_bench: %zu modes on the drivable area's edge (mini_val, 25 per token), %zu off-road for "
              "the devkit (stored verdicts)\n\n",
              modes.size(), devkit_off);

  std::map<std::string, std::unique_ptr<ev::TiledDrivableArea>> tiled;
  std::map<std::string, std::unique_ptr<ev::PolygonDrivableArea>> polygon;
  auto t = Clock::now();
  for (const Mode& m : modes) {
    if (!tiled.count(m.map)) tiled[m.map] = ev::load_tiled_drivable_area(dataroot, m.map, "bench");
  }
  const double tiled_load_s = since(t);
  t = Clock::now();
  for (const Mode& m : modes) {
    if (!polygon.count(m.map)) polygon[m.map] = ev::load_polygon_drivable_area(dataroot, m.map, "bench");
  }
  const double polygon_load_s = since(t);

  const Pass cold = judge(modes, tiled), warm = judge(modes, tiled), poly = judge(modes, polygon);
  std::size_t rendered = 0, cached = 0;
  for (const auto& [name, area] : tiled) rendered += area->tiles_rendered(), cached += area->tiles_cached();
  const double our_peak = peak_rss_mib();

  std::printf("%-34s %9s %12s %12s %10s\n", "", "load s", "ms/mode", "ms/mode warm", "disagree");
  std::printf("%-34s %9.3f %12.4f %12.4f %10zu\n", "covernet tiled mask (exact)", tiled_load_s,
              1e3 * cold.seconds / double(modes.size()), 1e3 * warm.seconds / double(modes.size()), cold.disagree);
  std::printf("%-34s %9.3f %12.4f %12s %10zu\n", "covernet polygon test (before)", polygon_load_s,
              1e3 * poly.seconds / double(modes.size()), "-", poly.disagree);
  std::printf("tiles: %zu rendered, %zu cached (%.1f MiB of tiles); bench peak RSS %.0f MiB\n", rendered, cached,
              double(cached) * 256 * 256 / 1048576.0, our_peak);

  if (devkit.empty()) {
    std::printf("\n(devkit not timed: give --devkit <nuscenes-devkit>/python-sdk)\n");
    return cold.disagree == 0 ? 0 : 1;
  }
  const fs::path script = fs::path(COVERNET_SOURCE_DIR) / "bench/devkit_off_road.py";
  const fs::path shims = fs::path(COVERNET_SHARED_DATA).parent_path() / "tools/devkit/shims";
  const std::string cmd = "PYTHONPATH='" + devkit + ":" + shims.string() + "' /usr/bin/python3 '" + script.string() +
                          "' '" + dataroot.string() + "' '" + fixture.string() + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  double tables_s = 0, masks_s = 0, modes_s = 0, peak = 0;
  std::size_t n = 0;
  char verdicts[8192] = {0};
  const bool ok = p && std::fscanf(p, "%lf %lf %lf %lf %zu %8191s", &tables_s, &masks_s, &modes_s, &peak, &n,
                                   verdicts) == 6;
  if (p) ::pclose(p);
  if (!ok || n != modes.size()) {
    std::fprintf(stderr, "off_road_bench: the devkit child failed: %s\n", cmd.c_str());
    return 1;
  }
  std::size_t live_disagree = 0, live_vs_stored = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool off = verdicts[i] == '1';
    live_disagree += off != cold.verdicts[i];
    live_vs_stored += off != modes[i].devkit_off;
  }
  const double devkit_ms = 1e3 * modes_s / double(n), ours_ms = 1e3 * warm.seconds / double(modes.size());
  std::printf("\ndevkit (same run): tables %.2f s, whole masks of every map %.2f s, %.4f ms/mode, peak RSS %.0f MiB\n",
              tables_s, masks_s, devkit_ms, peak);
  std::printf("devkit vs covernet tiled, live: %zu of %zu modes judged differently (devkit live vs stored: %zu)\n",
              live_disagree, n, live_vs_stored);
  std::printf("per mode: covernet %.1fx faster (warm); map load: devkit %.2f s vs covernet %.3f s (%.0fx); "
              "peak memory %.0f MiB vs %.0f MiB\n",
              devkit_ms / ours_ms, masks_s, tiled_load_s, masks_s / tiled_load_s, peak, our_peak);
  return live_disagree == 0 && cold.disagree == 0 ? 0 : 1;
}
