// trajset_bench: how fast the fixed-set greedy cover is.
//  1. 5k candidates at epsilon 2, 4, 8: our cover against the numpy reference
//     (shared/bench/setcover_ref.py) on the same .npy file in the same run; the sets must
//     be identical, and the ratio of the two algorithm times is printed.
//  2. 20k and 200k candidates at epsilon 2, 4, 8: time and peak memory, each case in a
//     child process so that peak RSS belongs to that case alone.
//  3. Dynamic and hybrid sets, 20k candidates with their states, the default profile grid:
//     the profile table (RK4 integrations), the P x N cover relation (the hot loop), the
//     greedy over profiles and the fixed cover of the leftovers, at epsilon 1, 2, 4, 8.
//  4. Coverage of a hybrid set (epsilon 2, built from those 20k candidates) of 10k
//     held-out futures, each at its own speed: coverage_of_dynamic_set against the old
//     way (the set materialised once per trajectory, as nearest_in_dynamic_set did), the
//     old way timed on a sample and scaled to all.
//  5. The joint hybrid against the paper's order and the fixed cover (--joint-only).
//  6. The speed-conditioned builders (speed_conditioned_set.hpp: one fixed cover or
//     joint hybrid per speed bin) on 20k and 200k candidates at epsilon 2, against the
//     fixed cover of the same candidates in the same run: seconds, bins, elements per
//     candidate's own bin (mean, max); speed_fixed also refined by 3 refine_to_means
//     iterations ("speed_fixed r3") (--speed-only).
// Candidates are plausible vehicle futures from the built-in kinematic sampler.
// A plain program rather than Google Benchmark: the figures that matter are a
// comparison with an external process and per-case peak memory.
//
// Usage: trajset_bench [--quick] [--dynamic-only] [--coverage-only] [--joint-only] [--speed-only]
//                      [--reference PATH/setcover_ref.py]
//                      [--python PYTHON]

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
#include <sstream>
#include <string>
#include <vector>

#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/detail/joint_cover.hpp"
#include "covernet/trajset/detail/neighbor_index.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "covernet/trajset/detail/profile_cover.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/hybrid_set.hpp"
#include "covernet/trajset/set_io.hpp"

namespace fs = std::filesystem;
using namespace covernet::trajset;

namespace {

TrajectorySet candidates(std::size_t n) {
  CandidateSamplerOptions options;
  options.count = n;
  options.seed = 2020;
  return sample_candidates(options).futures;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

FixedCoverResult cover(const TrajectorySet& set, double eps) {
  FixedCoverOptions options;
  options.epsilon_m = eps;
  options.show_progress = false;
  return greedy_cover(set, options);
}

// Runs the numpy reference; returns its own reported algorithm seconds, or < 0.
double run_reference(const std::string& python, const fs::path& script, const fs::path& in,
                     double eps, const fs::path& out) {
  const std::string cmd = python + " " + script.string() + " " + in.string() + " " +
                          std::to_string(eps) + " " + out.string() + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) text += buf;
  if (::pclose(pipe) != 0) {
    std::cerr << "reference failed: " << text;
    return -1;
  }
  // "picked K in S s"
  std::size_t k = 0;
  double seconds = -1;
  if (std::sscanf(text.c_str(), "picked %zu in %lf s", &k, &seconds) != 2) return -1;
  return seconds;
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  std::stringstream sa, sb;
  sa << fa.rdbuf();
  sb << fb.rdbuf();
  return sa.str() == sb.str();
}

void compare_with_reference(const std::string& python, const fs::path& script, std::size_t n) {
  const fs::path dir = fs::temp_directory_path() / ("covernet_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const TrajectorySet set = candidates(n);
  const fs::path in = dir / "candidates.npy";
  write_trajectory_set_npy(in, set);
  std::printf("\n== greedy cover vs numpy reference, %zu candidates ==\n", n);
  std::printf("%8s %6s %14s %14s %9s %s\n", "epsilon", "K", "covernet s", "numpy s", "ratio",
              "same set");
  for (double eps : {2.0, 4.0, 8.0}) {
    std::vector<double> ours;
    FixedCoverResult result;
    for (int r = 0; r < 5; ++r) {
      result = cover(set, eps);
      ours.push_back(result.seconds);
    }
    const fs::path ref_out = dir / "ref.npy", our_out = dir / "ours.npy";
    write_trajectory_set_npy(our_out, set.subset(result.chosen));
    const double ref_s = run_reference(python, script, in, eps, ref_out);
    if (ref_s < 0) {
      std::printf("%8.1f %6zu %14.4f %14s\n", eps, result.chosen.size(), median(ours), "n/a");
      continue;
    }
    std::printf("%8.1f %6zu %14.4f %14.3f %8.0fx %s\n", eps, result.chosen.size(), median(ours),
                ref_s, ref_s / median(ours), same_file(ref_out, our_out) ? "yes" : "NO");
  }
  fs::remove_all(dir);
}

// One scale case, run by the child: prints "K seconds pairs" on stdout.
int run_case(std::size_t n, double eps) {
  const TrajectorySet set = candidates(n);
  const FixedCoverResult result = cover(set, eps);
  std::printf("%zu %.6f %llu\n", result.chosen.size(), result.seconds,
              static_cast<unsigned long long>(result.neighbor_pairs));
  return 0;
}

// One scale case in a fresh process (fork + exec: libgomp's thread pool does not
// survive a plain fork), so that peak RSS is this case's alone.
void scale_case(std::size_t n, double eps) {
  int fds[2];
  if (::pipe(fds) != 0) return;
  const std::string n_arg = std::to_string(n), eps_arg = std::to_string(eps);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl("/proc/self/exe", "trajset_bench", "--case", n_arg.c_str(), eps_arg.c_str(),
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  ::close(fds[1]);
  std::string text;
  char buf[256];
  ssize_t got;
  while ((got = ::read(fds[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(got));
  ::close(fds[0]);
  int status = 0;
  rusage usage{};
  ::wait4(pid, &status, 0, &usage);
  std::size_t k = 0;
  double seconds = 0;
  unsigned long long pairs = 0;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 ||
      std::sscanf(text.c_str(), "%zu %lf %llu", &k, &seconds, &pairs) != 3) {
    std::printf("%9zu %8.1f  failed\n", n, eps);
    return;
  }
  std::printf("%9zu %8.1f %7zu %10.2f %12.1f %14.0f\n", n, eps, k, seconds,
              static_cast<double>(usage.ru_maxrss) / 1024.0,
              static_cast<double>(pairs) / static_cast<double>(n));
  std::fflush(stdout);
}


// Section 3: dynamic and hybrid sets on 20k candidates.
void dynamic_hybrid_section() {
  constexpr std::size_t kN = 20000;
  CandidateSamplerOptions sampler;
  sampler.count = kN;
  sampler.seed = 2020;
  const SampledCandidates sampled = sample_candidates(sampler);
  const std::vector<float> speeds = speeds_from_states(sampled.states, kN, "states");
  const std::vector<ControlProfile> profiles = make_control_profiles(ControlGridOptions{});
  const DynamicSetModel model;
  std::printf("\n== dynamic / hybrid sets, %zu candidates, %zu profiles (lat -4..4, lon -4..3 by 0.25 m/s^2) ==\n",
              kN, profiles.size());
  const auto start = std::chrono::steady_clock::now();
  const detail::ProfileTable table(model, profiles, speeds);
  const double table_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::size_t knots = 0;
  for (std::size_t k = 0; k < 4096; ++k) knots += table.has_knot(k);
  // Left-turn profiles copy their right-turn mirrors, so about half of these are integrated.
  std::printf("profile table: %zu knots x %zu profiles = %zu knot trajectories in %.2f s (%.2f us each)\n",
              knots, profiles.size(), knots * profiles.size(), table_s,
              1e6 * table_s / static_cast<double>(knots * profiles.size()));
  std::printf("%8s %9s %9s %10s %9s %9s %7s %11s %9s %9s %9s\n", "epsilon", "relation", "Mpairs/s",
              "pairs", "profiles", "dyn cov", "fixed+", "hybrid K", "fixed K", "greedy s", "leftover s");
  for (double eps : {1.0, 2.0, 4.0, 8.0}) {
    const detail::CoverRelation relation = detail::profile_cover_relation(table, sampled.futures, speeds, eps, false);
    DynamicCoverOptions options;
    options.epsilon_m = eps;
    options.show_progress = false;
    const DynamicCoverResult cover = detail::greedy_profile_cover(relation, options);
    std::vector<std::size_t> left;
    for (std::size_t i = 0; i < kN; ++i) {
      if (!cover.covered[i]) left.push_back(i);
    }
    FixedCoverOptions fixed;
    fixed.epsilon_m = eps;
    fixed.show_progress = false;
    const FixedCoverResult leftovers = greedy_cover(sampled.futures.subset(left), fixed);
    const FixedCoverResult all_fixed = greedy_cover(sampled.futures, fixed);
    const double mpairs = static_cast<double>(profiles.size()) * kN / relation.seconds / 1e6;
    std::printf("%8.1f %8.3fs %9.0f %10zu %9zu %8.1f%% %7zu %11zu %9zu %9.4f %9.3f\n", eps, relation.seconds, mpairs,
                relation.candidates.size(), cover.chosen.size(),
                100.0 * static_cast<double>(cover.n_covered) / kN, leftovers.chosen.size(),
                cover.chosen.size() + leftovers.chosen.size(), all_fixed.chosen.size(), cover.greedy_seconds,
                leftovers.seconds);
  }
}

// Section 5: the joint greedy hybrid against the paper's order and the fixed cover, in the
// same run: sizes and seconds per stage (the relation is shared by both hybrids).
void joint_hybrid_section(const std::vector<std::size_t>& sizes) {
  const std::vector<ControlProfile> profiles = make_control_profiles(ControlGridOptions{});
  const DynamicSetModel model;
  for (std::size_t n : sizes) {
    CandidateSamplerOptions sampler;
    sampler.count = n;
    sampler.seed = 2020;
    const SampledCandidates sampled = sample_candidates(sampler);
    const std::vector<float> speeds = speeds_from_states(sampled.states, n, "states");
    std::printf("\n== joint hybrid vs profiles first vs fixed, %zu candidates, %zu profiles ==\n", n, profiles.size());
    const auto t0 = std::chrono::steady_clock::now();
    const detail::ProfileTable table(model, profiles, speeds);
    std::printf("profile table %.2f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::printf("%8s %9s | %8s %8s %9s | %8s %8s | %8s %8s %9s | %8s %9s\n", "epsilon", "relation", "joint K",
                "of dyn", "joint s", "pruned K", "prune s", "paper K", "of dyn", "paper s", "fixed K", "fixed s");
    for (double eps : {2.0, 4.0}) {
      const detail::CoverRelation relation = detail::profile_cover_relation(table, sampled.futures, speeds, eps, false);
      DynamicCoverOptions options;
      options.epsilon_m = eps;
      options.show_progress = false;
      auto start = std::chrono::steady_clock::now();
      const detail::NeighborIndex index(sampled.futures, eps);
      const detail::JointCoverResult joint = detail::joint_greedy_cover(relation, index, options);
      const double joint_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      // The reverse delete the hybrid builder runs by default (HybridSetOptions::drop_redundant).
      detail::JointCoverResult pruned = joint;
      start = std::chrono::steady_clock::now();
      detail::drop_redundant_picks(relation, index, pruned);
      const double prune_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      start = std::chrono::steady_clock::now();
      const DynamicCoverResult cover = detail::greedy_profile_cover(relation, options);
      std::vector<std::size_t> left;
      for (std::size_t i = 0; i < n; ++i) {
        if (!cover.covered[i]) left.push_back(i);
      }
      FixedCoverOptions fixed;
      fixed.epsilon_m = eps;
      fixed.show_progress = false;
      const FixedCoverResult leftovers = greedy_cover(sampled.futures.subset(left), fixed);
      const double paper_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const FixedCoverResult all_fixed = greedy_cover(sampled.futures, fixed);
      std::printf("%8.1f %8.2fs | %8zu %8zu %8.2fs | %8zu %7.2fs | %8zu %8zu %8.2fs | %8zu %8.2fs\n", eps,
                  relation.seconds, joint.profiles.size() + joint.fixed.size(), joint.profiles.size(), joint_s,
                  pruned.picks.size(), prune_s, cover.chosen.size() + leftovers.chosen.size(), cover.chosen.size(), paper_s,
                  all_fixed.chosen.size(), all_fixed.seconds);
    }
  }
}

// Section 6: the speed-conditioned builders against the fixed cover, same candidates.
void speed_section(const std::vector<std::size_t>& sizes) {
  const std::vector<ControlProfile> profiles = make_control_profiles(ControlGridOptions{});
  constexpr double kEps = 2.0;
  for (std::size_t n : sizes) {
    CandidateSamplerOptions sampler;
    sampler.count = n;
    sampler.seed = 2020;
    const SampledCandidates sampled = sample_candidates(sampler);
    const std::vector<float> speeds = speeds_from_states(sampled.states, n, "states");
    std::printf("\n== speed-conditioned sets vs the fixed cover, %zu candidates, epsilon %.1f ==\n", n, kEps);
    std::printf("%-15s %6s %10s %14s %10s\n", "set", "bins", "seconds", "mean per agent", "max");
    FixedCoverOptions fixed;
    fixed.epsilon_m = kEps;
    fixed.show_progress = false;
    const FixedCoverResult all_fixed = greedy_cover(sampled.futures, fixed);
    std::printf("%-15s %6d %9.2fs %14zu %10zu\n", "fixed", 1, all_fixed.seconds, all_fixed.chosen.size(),
                all_fixed.chosen.size());
    // speed_fixed, then the same refined by 3 refine_to_means iterations, then speed_hybrid.
    for (const auto& [family, refine] : {std::pair{BinFamily::kFixed, std::size_t{0}},
                                         std::pair{BinFamily::kFixed, std::size_t{3}},
                                         std::pair{BinFamily::kHybrid, std::size_t{0}}}) {
      SpeedConditionedOptions options;
      options.family = family;
      options.epsilon_m = kEps;
      options.refine_iterations = refine;
      options.show_progress = false;
      const auto start = std::chrono::steady_clock::now();
      const SpeedConditionedSet set = build_speed_conditioned_set(sampled.futures, speeds, profiles, options);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      double total = 0.0;
      std::size_t largest = 0;
      for (const float v : speeds) {
        const std::size_t k = set.size_at(v);
        total += static_cast<double>(k);
        largest = std::max(largest, k);
      }
      const char* name = family == BinFamily::kHybrid ? "speed_hybrid" : refine > 0 ? "speed_fixed r3" : "speed_fixed";
      std::printf("%-15s %6zu %9.2fs %14.0f %10zu\n", name, set.bins.size(), seconds,
                  total / static_cast<double>(n), largest);
    }
  }
}

// Section 4: coverage of a hybrid set at each held-out trajectory's speed.
void state_coverage_section() {
  constexpr std::size_t kCandidates = 20000, kHeldOut = 10000, kOldWaySample = 500;
  const auto sample = [](std::size_t n, std::uint64_t seed) {
    CandidateSamplerOptions sampler;
    sampler.count = n;
    sampler.seed = seed;
    return sample_candidates(sampler);
  };
  const SampledCandidates train = sample(kCandidates, 2020), held_out = sample(kHeldOut, 2021);
  const std::vector<float> train_speeds = speeds_from_states(train.states, kCandidates, "states");
  const std::vector<float> speeds = speeds_from_states(held_out.states, kHeldOut, "states");
  // The paper's hybrid: profiles first, then a fixed cover of what they miss.
  const std::vector<ControlProfile> grid = make_control_profiles(ControlGridOptions{});
  DynamicCoverOptions options;
  options.show_progress = false;
  const DynamicCoverResult picked = prune_profiles(train.futures, train_speeds, grid, options);
  DynamicSet set;
  set.model = options.model;
  set.hybrid = true;
  set.epsilon_m = options.epsilon_m;
  for (std::size_t p : picked.chosen) set.profiles.push_back(grid[p]);
  std::vector<std::size_t> left;
  for (std::size_t i = 0; i < kCandidates; ++i) {
    if (!picked.covered[i]) left.push_back(i);
  }
  const TrajectorySet leftovers = train.futures.subset(left);
  set.fixed = leftovers.subset(cover(leftovers, options.epsilon_m).chosen);
  std::printf("\n== coverage of a hybrid set at each trajectory's speed: %zu held-out futures, K = %zu "
              "(%zu profiles + %zu fixed, epsilon 2) ==\n",
              kHeldOut, set.size(), set.profiles.size(), set.fixed.size());

  std::vector<double> seconds;
  StateCoverage c;
  for (int r = 0; r < 3; ++r) {
    c = coverage_of_dynamic_set(set, held_out.futures, speeds, {1.0, 2.0, 4.0}, Metric::kMax, false);
    seconds.push_back(c.seconds);
  }
  // The old way on the first trajectories: materialise the whole set at each one's speed.
  std::vector<double> old_distance(kOldWaySample);
  const auto start = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(dynamic, 8)
  for (std::size_t i = 0; i < kOldWaySample; ++i) {
    const TrajectorySet at = set.materialise(speeds[i]);
    const TrajectorySet one(1, at.horizon(), std::vector<float>(held_out.futures.trajectory(i).begin(),
                                                                held_out.futures.trajectory(i).end()));
    old_distance[i] = nearest_elements(at, one, Metric::kMax, false).distance_m[0];
  }
  const double old_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() *
                       static_cast<double>(kHeldOut) / static_cast<double>(kOldWaySample);
  bool same = true;
  for (std::size_t i = 0; i < kOldWaySample; ++i) same = same && old_distance[i] == c.nearest.distance_m[i];
  std::printf("%12s %12s %9s %12s %9s %9s %9s %9s %9s %9s\n", "seconds", "old way s", "speed-up", "same dist",
              "cov@1", "cov@2", "cov@4", "p50 m", "p99 m", "elements");
  std::printf("%12.3f %12.1f %8.0fx %12s %8.1f%% %8.1f%% %8.1f%% %9.3f %9.3f %9.0f\n", median(seconds), old_s,
              old_s / median(seconds), same ? "yes" : "NO", 100.0 * c.covered[0], 100.0 * c.covered[1],
              100.0 * c.covered[2], c.distance.p50_m, c.distance.p99_m, c.mean_elements);
  std::printf("(old way: %zu trajectories timed, scaled to %zu)\n", kOldWaySample, kHeldOut);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as they are measured
  bool quick = false;
  bool dynamic_only = false;  // section 3 alone
  bool coverage_only = false;  // section 4 alone
  bool joint_only = false;     // section 5 alone
  bool speed_only = false;     // section 6 alone
  fs::path script = fs::path(COVERNET_SHARED_DATA) / ".." / "bench" / "setcover_ref.py";
  std::string python = "/usr/bin/python3";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    // Internal: one scale case in this process (what scale_case runs).
    if (arg == "--case" && i + 2 < argc) return run_case(std::stoul(argv[i + 1]), std::stod(argv[i + 2]));
    if (arg == "--quick") quick = true;
    else if (arg == "--dynamic-only") dynamic_only = true;
    else if (arg == "--coverage-only") coverage_only = true;
    else if (arg == "--joint-only") joint_only = true;
    else if (arg == "--speed-only") speed_only = true;
    else if (arg == "--reference" && i + 1 < argc) script = argv[++i];
    else if (arg == "--python" && i + 1 < argc) python = argv[++i];
    else {
      std::cerr << "usage: trajset_bench [--quick] [--dynamic-only] [--coverage-only] [--joint-only] [--speed-only]"
                   " [--reference setcover_ref.py] [--python PY]\n";
      return 2;
    }
  }
  std::printf("trajset_bench: %u hardware threads\n", std::max(1u, static_cast<unsigned>(::sysconf(_SC_NPROCESSORS_ONLN))));
  if (dynamic_only) {
    dynamic_hybrid_section();
    return 0;
  }
  if (coverage_only) {
    state_coverage_section();
    return 0;
  }
  const std::vector<std::size_t> joint_sizes = quick ? std::vector<std::size_t>{20000}
                                                     : std::vector<std::size_t>{20000, 200000};
  if (joint_only) {
    joint_hybrid_section(joint_sizes);
    return 0;
  }
  if (speed_only) {
    speed_section(joint_sizes);
    return 0;
  }
  if (fs::exists(script)) {
    compare_with_reference(python, script, 5000);
  } else {
    std::printf("numpy reference not found at %s: comparison skipped\n", script.c_str());
  }
  std::printf("\n== greedy cover at scale ==\n");
  std::printf("%9s %8s %7s %10s %12s %14s\n", "N", "epsilon", "K", "seconds", "peak MiB",
              "neighbours/N");
  const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{20000}
                                               : std::vector<std::size_t>{20000, 200000};
  for (std::size_t n : sizes) {
    for (double eps : {2.0, 4.0, 8.0}) scale_case(n, eps);
  }
  dynamic_hybrid_section();
  state_coverage_section();
  joint_hybrid_section(joint_sizes);
  speed_section(joint_sizes);
  return 0;
}
