#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/set_io.hpp"

namespace covernet::cli {

namespace {

using nlohmann::json;
using namespace covernet::trajset;

void check_epsilons(const std::vector<double>& epsilons, const std::string& flag) {
  if (epsilons.empty()) throw InputError(flag + ": at least one value is needed");
  for (double e : epsilons) {
    if (!(e > 0.0) || !std::isfinite(e)) {
      throw InputError(flag + ": " + std::to_string(e) + " is not a positive distance in metres");
    }
  }
}

struct FixedArgs {
  std::string candidates, out;
  double epsilon = 0.0;
  bool randomized = false;
  bool uncovered_only = false;
  std::uint64_t seed = 0;
  int repeats = 1;
  bool quiet = false;
};

int run_fixed(const FixedArgs& a) {
  check_epsilons({a.epsilon}, "--epsilon");
  if (a.repeats < 1) throw InputError("--repeats: " + std::to_string(a.repeats) + " must be >= 1");
  check_output_path(a.out, "--out");
  const TrajectorySet candidates = read_trajectory_set(a.candidates);
  if (candidates.empty()) throw InputError(located(a.candidates, "holds no trajectories"));
  FixedCoverOptions options;
  options.epsilon_m = a.epsilon;
  options.randomized = a.randomized;
  options.uncovered_only = a.uncovered_only;
  options.seed = a.seed;
  options.repeats = a.repeats;
  options.show_progress = !a.quiet;
  const FixedCoverResult result = greedy_cover(candidates, options);
  write_trajectory_set_npy(a.out, candidates.subset(result.chosen));
  json summary = {{"k", result.chosen.size()},
                  {"n_candidates", result.n_candidates},
                  {"epsilon", a.epsilon},
                  {"seconds", result.seconds},
                  {"randomized", a.randomized},
                  {"uncovered_only", a.uncovered_only},
                  {"out", a.out}};
  if (a.randomized) {
    summary["seed"] = a.seed;
    summary["repeats"] = a.repeats;
  }
  print_summary(summary);
  return 0;
}

struct CoverageArgs {
  std::string set, trajectories, metric = "max";
  std::vector<double> epsilons;
  bool quiet = false;
};

int run_coverage(const CoverageArgs& a) {
  check_epsilons(a.epsilons, "--epsilon");
  const auto metric = parse_metric(a.metric);
  if (!metric) throw InputError("--metric: '" + a.metric + "' is not one of max, mean, rms");
  const TrajectorySet set = read_trajectory_set(a.set);
  if (set.empty()) throw InputError(located(a.set, "holds no trajectories"));
  const TrajectorySet trajectories = read_trajectory_set(a.trajectories);
  if (trajectories.horizon() != set.horizon() && !trajectories.empty()) {
    throw InputError(located(a.trajectories, "has " + std::to_string(trajectories.horizon()) +
                                                 " points per trajectory, the set " + a.set +
                                                 " has " + std::to_string(set.horizon())));
  }
  const Nearest nearest = nearest_elements(set, trajectories, *metric, !a.quiet);
  const std::vector<double> covered = coverage_at(nearest, a.epsilons);
  double mean = 0.0;
  for (double d : nearest.distance_m) mean += d;
  if (!nearest.distance_m.empty()) mean /= static_cast<double>(nearest.distance_m.size());
  for (std::size_t e = 0; e < a.epsilons.size(); ++e) {
    std::cerr << "coverage at " << a.epsilons[e] << " m (" << a.metric << "): "
              << 100.0 * covered[e] << "%\n";
  }
  print_summary({{"epsilon", a.epsilons},
                 {"covered", covered},
                 {"n", trajectories.size()},
                 {"k", set.size()},
                 {"metric", a.metric},
                 {"mean_nearest_distance_m", mean}});
  return 0;
}

int run_info(const std::string& path) {
  const TrajectorySet set = read_trajectory_set(path);
  json summary = {{"k", set.size()}, {"horizon", set.horizon()}, {"file", path}};
  if (!set.empty()) {
    float lo[2] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    float hi[2] = {-lo[0], -lo[1]};
    for (std::size_t n = 0; n < set.values().size(); ++n) {
      lo[n % 2] = std::min(lo[n % 2], set.values()[n]);
      hi[n % 2] = std::max(hi[n % 2], set.values()[n]);
    }
    // The closest two elements under the max point-wise distance: how fine the set is.
    double closest = std::numeric_limits<double>::infinity();
#pragma omp parallel for reduction(min : closest) schedule(dynamic, 8)
    for (std::size_t i = 0; i < set.size(); ++i) {
      for (std::size_t j = i + 1; j < set.size(); ++j) {
        closest = std::min(closest, trajectory_distance_bounded(set.trajectory(i), set.trajectory(j),
                                                                Metric::kMax, closest));
      }
    }
    summary["x_range_m"] = {lo[0], hi[0]};
    summary["y_range_m"] = {lo[1], hi[1]};
    if (set.size() > 1) summary["closest_pair_max_distance_m"] = closest;
  }
  print_summary(summary);
  return 0;
}

struct SampleArgs {
  std::size_t count = 20000;
  std::uint64_t seed = 0;
  std::size_t horizon = 12;
  double dt = 0.5;
  std::string out, states_out;
};

int run_sample(const SampleArgs& a) {
  check_output_path(a.out, "--out");
  if (!a.states_out.empty()) check_output_path(a.states_out, "--states-out");
  CandidateSamplerOptions options;
  options.count = a.count;
  options.seed = a.seed;
  options.horizon = a.horizon;
  options.dt_s = a.dt;
  if (const std::string problem = options.validate(); !problem.empty()) throw InputError(problem);
  const SampledCandidates sampled = sample_candidates(options);
  write_trajectory_set_npy(a.out, sampled.futures);
  if (!a.states_out.empty()) io::write_npy(a.states_out, {a.count, 3}, sampled.states);
  print_summary({{"n", a.count}, {"horizon", a.horizon}, {"seed", a.seed}, {"out", a.out}});
  return 0;
}

struct CurveArgs {
  std::string candidates, out;
  std::vector<double> epsilons;
  bool quiet = false;
};

int run_curve(const CurveArgs& a) {
  check_epsilons(a.epsilons, "--epsilons");
  if (!a.out.empty()) check_output_path(a.out, "--out");
  const TrajectorySet candidates = read_trajectory_set(a.candidates);
  if (candidates.empty()) throw InputError(located(a.candidates, "holds no trajectories"));
  const std::vector<CurvePoint> curve = fixed_cover_curve(candidates, a.epsilons, !a.quiet);
  json sizes = json::array(), seconds = json::array();
  for (const CurvePoint& p : curve) {
    sizes.push_back(p.set_size);
    seconds.push_back(p.seconds);
    std::cerr << "epsilon " << p.epsilon_m << " m: " << p.set_size << " trajectories\n";
  }
  const json summary = {{"epsilon", a.epsilons},
                        {"fixed", sizes},
                        {"seconds", seconds},
                        {"n_candidates", candidates.size()}};
  if (!a.out.empty()) io::write_text_atomic(a.out, summary.dump(2) + "\n");
  print_summary(summary);
  return 0;
}

}  // namespace

void add_trajset_commands(CLI::App& app, Action& action) {
  CLI::App* trajset = app.add_subcommand("trajset", "Build, measure and inspect trajectory sets");
  trajset->require_subcommand(1);

  {
    auto args = std::make_shared<FixedArgs>();
    CLI::App* c = trajset->add_subcommand("fixed", "Fixed set by greedy cover (paper §3.2)");
    c->add_option("--candidates", args->candidates, "Candidate trajectories [N, T, 2] (.npy | .pkl)")
        ->required();
    c->add_option("--epsilon", args->epsilon, "Tolerance of the max point-wise L2 distance, m")
        ->required();
    c->add_flag("--randomized", args->randomized, "Weighted random greedy (paper appendix)");
    c->add_flag("--uncovered-only", args->uncovered_only,
                "Pick only uncovered candidates (the paper's wording; default: as the reference)");
    c->add_option("--seed", args->seed, "Seed of the randomized variant");
    c->add_option("--repeats", args->repeats, "Randomized: bags drawn, smallest kept");
    c->add_option("--out", args->out, "Output set [K, T, 2] float32 .npy")->required();
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_fixed(*args); }; });
  }
  {
    auto args = std::make_shared<CoverageArgs>();
    CLI::App* c = trajset->add_subcommand("coverage", "Coverage of trajectories by a set");
    c->add_option("--set", args->set, "Trajectory set (.npy | .pkl)")->required();
    c->add_option("--trajectories", args->trajectories, "Held-out trajectories [N, T, 2] .npy")
        ->required();
    c->add_option("--epsilon", args->epsilons, "Tolerance(s) in m, comma separated")
        ->required()
        ->delimiter(',');
    c->add_option("--metric", args->metric, "max | mean | rms point-wise L2 distance")
        ->capture_default_str();
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_coverage(*args); }; });
  }
  {
    auto path = std::make_shared<std::string>();
    CLI::App* c = trajset->add_subcommand("info", "Size and extent of a trajectory set");
    c->add_option("--set", *path, "Trajectory set (.npy | .pkl)")->required();
    c->callback([&action, path] { action = [path] { return run_info(*path); }; });
  }
  {
    auto args = std::make_shared<SampleArgs>();
    CLI::App* c = trajset->add_subcommand(
        "sample", "Plausible vehicle futures from a kinematic sampler (built-in candidates)");
    c->add_option("--count", args->count, "Number of futures")->capture_default_str();
    c->add_option("--seed", args->seed, "Seed")->capture_default_str();
    c->add_option("--horizon", args->horizon, "Points per future")->capture_default_str();
    c->add_option("--dt", args->dt, "Seconds between points")->capture_default_str();
    c->add_option("--out", args->out, "Futures [N, T, 2] float32 .npy")->required();
    c->add_option("--states-out", args->states_out,
                  "Present states [N, 3] (speed, accel, yaw rate) float32 .npy");
    c->callback([&action, args] { action = [args] { return run_sample(*args); }; });
  }
  {
    auto args = std::make_shared<CurveArgs>();
    CLI::App* c = trajset->add_subcommand("curve", "Set size versus epsilon (fixed sets)");
    c->add_option("--candidates", args->candidates, "Candidate trajectories (.npy | .pkl)")
        ->required();
    c->add_option("--epsilons", args->epsilons, "Tolerances in m, comma separated")
        ->required()
        ->delimiter(',');
    c->add_option("--out", args->out, "Curve JSON");
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_curve(*args); }; });
  }
}

}  // namespace covernet::cli
