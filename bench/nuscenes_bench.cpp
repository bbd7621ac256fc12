// nuscenes_bench: how fast and how small the nuScenes data layer is.
//  1. Table load time and peak memory for the real mini dataroot (shared/data).
//  2. The same for a large dataroot generated here by replicating mini's scenes,
//     samples, instances and annotations with fresh tokens until it holds >= 1 M
//     annotations (trainval has ~1.2 M), written into a temporary folder.
//  3. PredictHelper throughput: AgentSamples (2 s past, 6 s future, kinematics) per
//     second over mini's prediction tokens; map load time and box queries per second.
// Each load runs in a fresh child process (this program re-executed) so that its peak
// RSS is its own. A plain program printing figures, like trajset_bench.
//
// Usage: nuscenes_bench [--replicas N] [--keep DIR]   (--keep: generate into DIR once,
// keep it and reuse it on later runs)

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
  std::size_t annotations = 0;
};

LoadFigures load_in_child(const std::string& self, const std::string& root, const std::string& version) {
  const std::string cmd = "'" + self + "' --child-load '" + root + "' '" + version + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run " + cmd);
  LoadFigures f;
  if (std::fscanf(p, "%lf %lf %lf %zu", &f.seconds, &f.cpu_seconds, &f.peak_mib, &f.annotations) != 4) {
    ::pclose(p);
    throw std::runtime_error("child load failed: " + cmd);
  }
  ::pclose(p);
  return f;
}

// Replicates the mini tables `replicas` times with fresh tokens: replica r's token for
// an original token number k is the 8 hex digits of r then 24 of k.
void write_replicated(const fs::path& mini, const fs::path& out, int replicas) {
  const fs::path src = mini / "v1.0-mini", dst = out / "v1.0-big";
  fs::create_directories(dst);
  std::map<std::string, json> t;
  for (const char* name : {"category", "log", "map", "scene", "sample", "instance", "sample_annotation"}) {
    t[name] = json::parse(covernet::io::read_file(src / (std::string(name) + ".json")));
  }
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
  // Shared tables: as they are.
  for (const char* name : {"category", "log", "map"}) {
    std::ofstream(dst / (std::string(name) + ".json")) << t[name].dump();
  }
  const std::map<std::string, std::vector<std::string>> links = {
      {"scene", {"token", "first_sample_token", "last_sample_token"}},
      {"sample", {"token", "prev", "next", "scene_token"}},
      {"instance", {"token", "first_annotation_token", "last_annotation_token"}},
      {"sample_annotation", {"token", "sample_token", "instance_token", "prev", "next"}}};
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
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 4 && std::string(argv[1]) == "--child-load") return child_load(argv[2], argv[3]);
  int replicas = 0;
  std::string keep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--replicas" && i + 1 < argc) replicas = std::atoi(argv[++i]);
    else if (a == "--keep" && i + 1 < argc) keep = argv[++i];
    else {
      std::cerr << "usage: nuscenes_bench [--replicas N] [--keep DIR]\n";
      return 2;
    }
  }
  const fs::path shared = std::getenv("COVERNET_SHARED_DATA") ? std::getenv("COVERNET_SHARED_DATA") : COVERNET_SHARED_DATA;
  const fs::path mini = shared / "nuscenes-mini-real";
  if (!fs::exists(mini / "v1.0-mini")) {
    std::cerr << "nuscenes_bench: " << mini << " is absent (needs ../shared/data)\n";
    return 1;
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

  // 2. Replicated.
  const ns::Tables mini_tables = ns::Tables::load(mini, "v1.0-mini");
  if (replicas <= 0) {
    replicas = static_cast<int>((1000000 + mini_tables.sample_annotation.size() - 1) / mini_tables.sample_annotation.size());
  }
  const fs::path big = keep.empty() ? fs::temp_directory_path() / ("covernet_nuscenes_bench_" + std::to_string(::getpid()))
                                    : fs::path(keep);
  auto t = Clock::now();
  const bool reuse = fs::exists(big / "v1.0-big/sample_annotation.json");
  if (!reuse) write_replicated(mini, big, replicas);
  const double gen_s = since(t);
  const auto bytes = fs::file_size(big / "v1.0-big/sample_annotation.json");
  const LoadFigures b = load_in_child(self, big.string(), "v1.0-big");
  if (reuse) std::printf("(reusing the replicated dataroot in %s)\n", big.c_str());
  std::printf("replicated tables (%d x mini, generated in %.1f s, sample_annotation.json %.0f MB): %zu annotations, "
              "load %.2f s wall / %.2f s CPU, peak RSS %.1f MiB (%.0f bytes/annotation incl. the file buffer)\n",
              replicas, gen_s, bytes / 1e6, b.annotations, b.seconds, b.cpu_seconds, b.peak_mib,
              b.peak_mib * 1048576.0 / static_cast<double>(b.annotations));
  if (keep.empty()) fs::remove_all(big);

  // 3. Helper throughput over every mini prediction token.
  const ns::PredictHelper helper(mini_tables);
  std::vector<std::string> tokens;
  for (const char* split : {"mini_train", "mini_val"}) {
    const auto s = ns::load_prediction_split(mini, split).tokens;
    tokens.insert(tokens.end(), s.begin(), s.end());
  }
  std::size_t n = 0, points = 0;
  t = Clock::now();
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
