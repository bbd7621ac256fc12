// nuscenes_bench: how fast and how small the nuScenes data layer is.
//  1. Table load time and peak memory for the real mini dataroot (shared/data).
//  2. The same for large dataroots generated here by replicating mini's scenes,
//     samples, instances and annotations (and, for the devkit, sample_data and ego_pose)
//     with fresh tokens: 20x mini (368k annotations, issue 20's setting) and 66x (1.21 M,
//     trainval's ~1.2 M), written into a temporary folder. With --devkit, the devkit's
//     NuScenes(version, dataroot, verbose=False) is timed on the same dataroot in the same
//     run (bench/devkit_load.py in a python3 child), and the ratios printed.
//  3. PredictHelper throughput: AgentSamples (2 s past, 6 s future, kinematics) per
//     second over mini's prediction tokens; map load time and box queries per second.
// Each load runs in a fresh child process (this program re-executed) so that its peak
// RSS is its own. A plain program printing figures, like trajset_bench.
//
// Usage: nuscenes_bench [--replicas N]... [--keep DIR] [--devkit DIR]
//   --replicas N  replicate N times instead (repeatable; default 20 and 66)
//   --keep DIR    generate into DIR/xN once, keep it and reuse it on later runs
//   --devkit DIR  a nuscenes-devkit checkout (DIR/python-sdk) or its python-sdk folder

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/atomic_file.hpp"

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux: KiB
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Child: load the tables once and print "wall_s cpu_s peak_mib annotations". CPU time
// (user + system) is the figure that does not depend on what else the machine runs.
int child_load(const std::string& root, const std::string& version) {
  const auto t = Clock::now();
  const double cpu0 = cpu_seconds();
  const ns::Tables tables = ns::Tables::load(root, version);
  const double s = since(t);
  std::printf("%.3f %.3f %.1f %zu\n", s, cpu_seconds() - cpu0, peak_rss_mib(), tables.sample_annotation.size());
  return 0;
}

struct LoadFigures {
  double seconds = 0, cpu_seconds = 0, peak_mib = 0;
  double import_peak_mib = 0;  // devkit only: the peak before the load (interpreter + imports)
  double process_seconds = 0;  // the child's whole life as the parent sees it: start, imports, load, exit
  std::size_t annotations = 0;
};

// Runs `cmd`, which prints "wall_s cpu_s peak_mib [import_peak_mib] annotations".
std::optional<LoadFigures> run_child(const std::string& cmd, bool with_import_peak) {
  const auto start = Clock::now();
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return std::nullopt;
  LoadFigures f;
  const int got = with_import_peak ? std::fscanf(p, "%lf %lf %lf %lf %zu", &f.seconds, &f.cpu_seconds, &f.peak_mib,
                                                 &f.import_peak_mib, &f.annotations)
                                   : std::fscanf(p, "%lf %lf %lf %zu", &f.seconds, &f.cpu_seconds, &f.peak_mib,
                                                 &f.annotations);
  const int status = ::pclose(p);
  f.process_seconds = since(start);
  if (got != (with_import_peak ? 5 : 4) || status != 0) return std::nullopt;
  return f;
}

LoadFigures load_in_child(const std::string& self, const std::string& root, const std::string& version) {
  const std::string cmd = "'" + self + "' --child-load '" + root + "' '" + version + "'";
  const auto f = run_child(cmd, false);
  if (!f) throw std::runtime_error("child load failed: " + cmd);
  return *f;
}

// The devkit's load in a python3 child (bench/devkit_load.py); nullopt if it fails.
std::optional<LoadFigures> devkit_load_in_child(const fs::path& devkit, const fs::path& shims,
                                                const std::string& root, const std::string& version) {
  // Debian's interpreter, where python3-numpy and friends install.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = "PYTHONPATH='" + devkit.string() + ":" + shims.string() + "' " + python + " '" +
                          COVERNET_SOURCE_DIR + "/bench/devkit_load.py' '" + root + "' '" + version + "'";
  return run_child(cmd, true);
}

// Replicates the mini tables `replicas` times with fresh tokens: replica r's token for
// an original token number k is the 8 hex digits of r then 24 of k.
void write_replicated(const fs::path& mini, const fs::path& out, int replicas) {
  const fs::path src = mini / "v1.0-mini", dst = out / "v1.0-big";
  fs::create_directories(dst);
  std::map<std::string, json> t;
  for (const char* name : {"category", "log", "map", "scene", "sample", "instance", "sample_annotation",
                           "sample_data", "ego_pose"}) {
    t[name] = json::parse(covernet::io::read_file(src / (std::string(name) + ".json")));
  }
  // The devkit checks each log's map mask file exists, so maps/ must be there too.
  fs::create_directory_symlink(fs::canonical(mini / "maps"), out / "maps");
  std::map<std::string, std::size_t> ids;
  const auto id_of = [&](const std::string& tok) {
    return ids.emplace(tok, ids.size()).first->second;
  };
  const auto renamed = [&](const json& v, int r) -> json {
    if (!v.is_string() || v.get<std::string>().size() != 32) return v;
    char buf[40];
    std::snprintf(buf, sizeof buf, "%08x%024zx", r, id_of(v.get<std::string>()));
    return std::string(buf);
  };
  // Shared tables: as they are. attribute ... calibrated_sensor only for the devkit,
  // which reads every table.
  for (const char* name : {"category", "log", "map"}) {
    std::ofstream(dst / (std::string(name) + ".json")) << t[name].dump();
  }
  for (const char* name : {"attribute", "visibility", "sensor", "calibrated_sensor"}) {
    fs::copy_file(src / (std::string(name) + ".json"), dst / (std::string(name) + ".json"));
  }
  const std::map<std::string, std::vector<std::string>> links = {
      {"scene", {"token", "first_sample_token", "last_sample_token"}},
      {"sample", {"token", "prev", "next", "scene_token"}},
      {"instance", {"token", "first_annotation_token", "last_annotation_token"}},
      {"sample_annotation", {"token", "sample_token", "instance_token", "prev", "next"}},
      // Replicated for the devkit, which resolves every sample_data's sample.
      {"sample_data", {"token", "sample_token", "ego_pose_token", "prev", "next"}},
      {"ego_pose", {"token"}}};
  for (const auto& [name, fields] : links) {
    std::ofstream o(dst / (name + ".json"));
    o << "[";
    bool first = true;
    for (int r = 0; r < replicas; ++r) {
      for (json rec : t[name]) {
        for (const std::string& f : fields) rec[f] = renamed(rec[f], r);
        if (name == "scene") rec["name"] = rec["name"].get<std::string>() + "-r" + std::to_string(r);
        o << (first ? "\n" : ",\n") << rec.dump();
        first = false;
      }
    }
    o << "\n]\n";
  }
  std::ofstream(out / "complete");  // what a later --keep run checks before reusing
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The median of 5 covernet loads and one devkit load of BIG/v1.0-big, printed as rows.
// The devkit's runs between the second and the third of covernet's, so that on a machine
// whose load changes (other builds) both are measured over the same stretch of time.
void compare_loads(const std::string& self, const fs::path& big, int replicas, double gen_s, bool reused,
                   const std::optional<fs::path>& devkit, const fs::path& shims) {
  const auto mb = static_cast<double>(fs::file_size(big / "v1.0-big/sample_annotation.json")) / 1e6;
  std::vector<double> wall, cpu, process;
  LoadFigures c;
  std::optional<LoadFigures> d;
  for (int i = 0; i < 5; ++i) {
    if (i == 2 && devkit) d = devkit_load_in_child(*devkit, shims, big.string(), "v1.0-big");
    c = load_in_child(self, big.string(), "v1.0-big");
    wall.push_back(c.seconds);
    cpu.push_back(c.cpu_seconds);
    process.push_back(c.process_seconds);
  }
  const std::string gen = reused ? "reused" : "generated in " + std::to_string(static_cast<int>(gen_s + 0.5)) + " s";
  std::printf("%3dx mini: %zu annotations, sample_annotation.json %.0f MB (%s)\n", replicas, c.annotations, mb,
              gen.c_str());
  std::printf("  covernet  load %6.2f s wall  %6.2f s CPU  process %6.2f s  peak %7.1f MiB\n", median(wall),
              median(cpu), median(process), c.peak_mib);
  if (!devkit) return;
  if (!d) {
    std::printf("  devkit    did not run (its error is above)\n");
    return;
  }
  std::printf("  devkit    load %6.2f s wall  %6.2f s CPU  process %6.2f s  peak %7.1f MiB (%.0f MiB before the load)\n",
              d->seconds, d->cpu_seconds, d->process_seconds, d->peak_mib, d->import_peak_mib);
  std::printf("  covernet: load %.1fx faster (%.1fx in CPU), process %.1fx faster, peak memory 1/%.1f of the devkit's\n",
              d->seconds / median(wall), d->cpu_seconds / median(cpu), d->process_seconds / median(process),
              d->peak_mib / c.peak_mib);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--child-load") return child_load(argv[2], argv[3]);
  std::vector<int> replica_counts;
  std::string keep;
  std::optional<fs::path> devkit;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--replicas" && i + 1 < argc && std::atoi(argv[i + 1]) > 0) replica_counts.push_back(std::atoi(argv[++i]));
    else if (a == "--keep" && i + 1 < argc) keep = argv[++i];
    else if (a == "--devkit" && i + 1 < argc) devkit = argv[++i];
    else {
      std::cerr << "usage: nuscenes_bench [--replicas N]... [--keep DIR] [--devkit DIR]\n";
      return 2;
    }
  }
  if (replica_counts.empty()) replica_counts = {20, 66};
  const fs::path shared = std::getenv("COVERNET_SHARED_DATA") ? std::getenv("COVERNET_SHARED_DATA") : COVERNET_SHARED_DATA;
  const fs::path mini = shared / "nuscenes-mini-real";
  if (!fs::exists(mini / "v1.0-mini")) {
    std::cerr << "nuscenes_bench: " << mini << " is absent (needs ../shared/data)\n";
    return 1;
  }
  const fs::path shims = shared.parent_path() / "tools/devkit/shims";
  if (devkit && fs::exists(*devkit / "python-sdk/nuscenes")) devkit = *devkit / "python-sdk";
  if (!devkit) {
    std::printf("(no --devkit DIR: the devkit rows are skipped)\n");
  } else if (!fs::exists(*devkit / "nuscenes/nuscenes.py")) {
    std::printf("(no devkit at %s: the devkit rows are skipped)\n", devkit->c_str());
    devkit.reset();
  } else if (!fs::exists(shims)) {
    std::printf("(no devkit shims at %s: the devkit rows are skipped)\n", shims.c_str());
    devkit.reset();
  }
  const std::string self = fs::canonical("/proc/self/exe").string();

  // 1. Mini.
  std::vector<double> mini_s, mini_cpu;
  LoadFigures m;
  for (int i = 0; i < 5; ++i) {
    m = load_in_child(self, mini.string(), "v1.0-mini");
    mini_s.push_back(m.seconds);
    mini_cpu.push_back(m.cpu_seconds);
  }
  std::printf("mini tables: %zu annotations, load %.3f s wall / %.3f s CPU (medians of 5), peak RSS %.1f MiB\n",
              m.annotations, median(mini_s), median(mini_cpu), m.peak_mib);

  // 2. Replicated, covernet and the devkit on the same files in the same run.
  std::printf("\n== table load of replicated mini (covernet Tables::load, median of 5; devkit NuScenes(...), once,\n"
              "   between covernet's second and third;\n"
              "   each in a process of its own; load: the call alone; process: start to exit, as the parent\n"
              "   sees it (the devkit's includes python's start and its imports); peak RSS of that process) ==\n");
  for (const int replicas : replica_counts) {
    const fs::path big = keep.empty() ? fs::temp_directory_path() / ("covernet_nuscenes_bench_" + std::to_string(::getpid()))
                                      : fs::path(keep) / ("x" + std::to_string(replicas));
    const auto t = Clock::now();
    const bool reuse = fs::exists(big / "complete");
    if (!reuse) {
      fs::remove_all(big);
      write_replicated(mini, big, replicas);
    }
    compare_loads(self, big, replicas, since(t), reuse, devkit, shims);
    if (keep.empty()) fs::remove_all(big);
  }
  std::printf("\n");

  // 3. Helper throughput over every mini prediction token.
  const ns::Tables mini_tables = ns::Tables::load(mini, "v1.0-mini");
  const ns::PredictHelper helper(mini_tables);
  std::vector<std::string> tokens;
  for (const char* split : {"mini_train", "mini_val"}) {
    const auto s = ns::load_prediction_split(mini, split).tokens;
    tokens.insert(tokens.end(), s.begin(), s.end());
  }
  std::size_t n = 0, points = 0;
  auto t = Clock::now();
  while (since(t) < 2.0) {
    for (const std::string& tok : tokens) {
      points += helper.agent_sample(tok).future_agent.size();
      ++n;
    }
  }
  std::printf("helper: %.0f agent samples/s (%zu tokens, 2 s past + 6 s future + kinematics; %zu points)\n",
              static_cast<double>(n) / since(t), tokens.size(), points);

  // Map: load and box queries (a 100 m x 100 m view, all 12 layers, exact intersect).
  t = Clock::now();
  const ns::MapExpansion map = ns::MapExpansion::load(mini, "boston-seaport");
  const double map_s = since(t);
  std::size_t queries = 0, found = 0;
  t = Clock::now();
  while (since(t) < 1.0) {
    for (const std::string& tok : tokens) {
      const covernet::data::AgentSample s = helper.agent_sample(tok);
      if (s.map_name != "boston-seaport") continue;
      const ns::Box box = ns::Box::around(s.position(), 50, 50);
      for (int l = 0; l < ns::kMapLayerCount; ++l) found += map.records_in_box(static_cast<ns::MapLayer>(l), box).size();
      ++queries;
    }
  }
  std::printf("map boston-seaport: load %.2f s; %.0f box queries/s (12 layers each, helper included; %.1f records/query)\n",
              map_s, static_cast<double>(queries) / since(t), static_cast<double>(found) / std::max<std::size_t>(queries, 1));
  return 0;
}
