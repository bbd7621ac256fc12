#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/eval/on_road_set.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/augment.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/generalization.hpp"
#include "covernet/trajset/hybrid_set.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "covernet/viz/plot.hpp"
#include "covernet/viz/trajset_picture.hpp"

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
  std::string set, trajectories, states, metric = "max";
  std::vector<double> epsilons;
  // --on-road-tokens: the agent of each trajectory (nuscenes futures --tokens-out), whose
  // pose and map narrow its set to the elements that stay on the drivable area.
  std::string on_road_tokens, dataroot, version = "v1.0-mini";
  bool quiet = false;
};

// Where each trajectory's agent is: its frame and its map's drivable area, from the
// agents' tokens (`nuscenes futures --tokens-out`) and the dataroot they come from.
struct AgentPlaces {
  std::unique_ptr<eval::DrivableAreaCache> maps;  // owns the areas
  std::vector<geometry::AgentFrame> frames;
  std::vector<const eval::DrivableArea*> areas;
};

// TOKENS_FLAG and --dataroot go together; checked before any work.
void check_agent_place_flags(const std::string& tokens_flag, const std::string& tokens, const std::string& dataroot) {
  if (!tokens.empty() && dataroot.empty()) {
    throw InputError(tokens_flag + ": needs --dataroot, the dataroot the tokens and maps are from");
  }
  if (tokens.empty() && !dataroot.empty()) throw InputError("--dataroot: is only read with " + tokens_flag);
}

// After check_agent_place_flags.
AgentPlaces load_agent_places(const std::string& tokens_path, std::size_t n, const std::string& trajectories,
                              const std::string& dataroot, const std::string& version) {
  const json tokens = json::parse(io::read_file(tokens_path), nullptr, /*allow_exceptions=*/false);
  if (!tokens.is_array() || tokens.size() != n) {
    throw InputError(located(tokens_path, "must be a JSON list of one instance_sample token per trajectory of " +
                                              trajectories + " (" + std::to_string(n) +
                                              "), as nuscenes futures --tokens-out writes it"));
  }
  const data::nuscenes::Tables tables = data::nuscenes::Tables::load(dataroot, version);
  const data::nuscenes::PredictHelper helper(tables);
  AgentPlaces places;
  places.maps = std::make_unique<eval::DrivableAreaCache>(dataroot, "");
  places.frames.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!tokens[i].is_string()) throw InputError(located(tokens_path, "token " + std::to_string(i) + " is not a string"));
    const data::AgentSample agent = helper.agent_sample(tokens[i].get<std::string>());
    places.frames.emplace_back(agent.position(), agent.rotation);
    places.areas.push_back(places.maps->get(agent.map_name));
  }
  return places;
}

// The flags of load_agent_places: TOKENS_FLAG, --dataroot and --version.
void add_agent_place_flags(CLI::App* c, const std::string& tokens_flag, const std::string& row, const std::string& sets,
                           const std::string& where_reported, std::string& tokens, std::string& dataroot,
                           std::string& version) {
  c->add_option(tokens_flag, tokens,
                "The agent of each " + row + " (JSON list of instance_sample tokens, nuscenes futures --tokens-out): "
                "also measure " + sets + " narrowed per agent to the elements that stay on the drivable area at its "
                "pose " + where_reported);
  c->add_option("--dataroot", dataroot, tokens_flag + ": the nuScenes dataroot (tables and maps)");
  c->add_option("--version", version, tokens_flag + ": the table version")->capture_default_str();
}

// The set narrowed per agent to its drivable area (eval/on_road_set.hpp), as JSON.
json on_road_summary(const CoverageArgs& a, const SpeedConditionedSet& set, const TrajectorySet& trajectories,
                     std::span<const float> speeds) {
  const AgentPlaces places =
      load_agent_places(a.on_road_tokens, trajectories.size(), a.trajectories, a.dataroot, a.version);
  const eval::OnRoadSetCoverage c =
      eval::on_road_set_coverage(set, trajectories, speeds, places.frames, places.areas, a.epsilons, !a.quiet);
  for (std::size_t e = 0; e < a.epsilons.size(); ++e) {
    std::cerr << "on the road: " << c.mean_kept << " elements per agent, coverage at " << a.epsilons[e]
              << " m: " << 100.0 * c.covered[e] << "%\n";
  }
  return {{"elements_per_agent", {{"mean", c.mean_kept}, {"min", c.min_kept}, {"max", c.max_kept}}},
          {"covered", c.covered},
          {"without_elements", c.without_elements},
          {"trajectories_off_road", c.off_road},
          {"rule", "every point of an element, at the agent's pose, on the drivable area"},
          {"seconds", c.seconds}};
}

json distance_json(const DistanceSummary& d) {
  return {{"min", d.min_m}, {"p10", d.p10_m}, {"p50", d.p50_m}, {"p90", d.p90_m}, {"p95", d.p95_m},
          {"p99", d.p99_m}, {"max", d.max_m}, {"mean", d.mean_m}};
}

// A fixed set (.npy | .pkl) is measured as it is; a dynamic or hybrid set (.json) at each
// trajectory's own speed, which --states gives. With a fixed set --states is checked and
// ignored (a fixed set is the same at every speed), so one command line can compare both.
int run_coverage(const CoverageArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  check_epsilons(a.epsilons, "--epsilon");
  check_agent_place_flags("--on-road-tokens", a.on_road_tokens, a.dataroot);
  const auto metric = parse_metric(a.metric);
  if (!metric) throw InputError("--metric: '" + a.metric + "' is not one of max, mean, rms");
  const bool state_set = std::filesystem::path(a.set).extension() == ".json";
  if (state_set && a.states.empty()) {
    throw InputError("--states: " + a.set + " is a dynamic, hybrid or speed-conditioned set, materialised at " +
                     "each trajectory's speed: give the trajectories' states [N, 3] (.npy, as --states-out " +
                     "writes them)");
  }
  SpeedConditionedSet dynamic;  // a dynamic or hybrid set file reads as one bin
  TrajectorySet set;
  if (state_set) {
    dynamic = read_speed_conditioned_set(a.set);
  } else {
    set = read_trajectory_set(a.set);
  }
  const std::size_t k = state_set ? dynamic.max_size() : set.size();
  const std::size_t horizon = state_set ? dynamic.horizon() : set.horizon();
  if (k == 0) throw InputError(located(a.set, "holds no trajectories"));
  const TrajectorySet trajectories = read_trajectory_set(a.trajectories);
  if (trajectories.horizon() != horizon && !trajectories.empty()) {
    throw InputError(located(a.trajectories, "has " + std::to_string(trajectories.horizon()) +
                                                 " points per trajectory, the set " + a.set +
                                                 " has " + std::to_string(horizon)));
  }
  trajectories.check_finite(a.trajectories);
  std::vector<float> speeds;
  if (!a.states.empty()) {
    const io::NpyArray<float> states = io::read_npy_f32(a.states);
    const std::size_t n = trajectories.size();
    if (states.shape.size() != 2 || states.shape[1] != 3 || states.shape[0] != n) {
      throw InputError(located(a.states, "has shape " + io::shape_string(states.shape) + ", expected (" +
                                             std::to_string(n) + ", 3): (speed, accel, yaw rate) of each of the " +
                                             std::to_string(n) + " trajectories in " + a.trajectories));
    }
    speeds = speeds_from_states(states.values, n, a.states);
  }

  json summary = {{"epsilon", a.epsilons}, {"n", trajectories.size()}, {"k", k}, {"metric", a.metric}};
  std::vector<double> covered;
  DistanceSummary distance;
  if (state_set) {
    const StateCoverage c =
        coverage_of_speed_conditioned_set(dynamic, trajectories, speeds, a.epsilons, *metric, !a.quiet);
    covered = c.covered;
    distance = c.distance;
    if (dynamic.bins.size() == 1) {
      const DynamicSet& only = dynamic.bins.front();
      summary["kind"] = only.hybrid ? "hybrid" : "dynamic";
      summary["k_dynamic"] = only.profiles.size();
      summary["k_fixed"] = only.fixed.size();
    } else {
      summary["kind"] = "speed_conditioned";
      summary["family"] = bin_family_name(dynamic.family);
      summary["bins"] = dynamic.bins.size();
      summary["edges_mps"] = dynamic.edges_mps;
    }
    summary["elements_per_agent"] = {{"mean", c.mean_elements}, {"max", c.max_elements}};
  } else {
    const Nearest nearest = nearest_elements(set, trajectories, *metric, !a.quiet);
    covered = coverage_at(nearest, a.epsilons);
    distance = summarise_distances(nearest.distance_m);
    summary["kind"] = "fixed";
    summary["elements_per_agent"] = {{"mean", static_cast<double>(k)}, {"max", k}};
  }
  for (std::size_t e = 0; e < a.epsilons.size(); ++e) {
    std::cerr << "coverage at " << a.epsilons[e] << " m (" << a.metric << "): "
              << 100.0 * covered[e] << "%\n";
  }
  summary["covered"] = covered;
  if (!a.on_road_tokens.empty()) {
    // A fixed set is one bin of fixed elements; speeds do not matter to it.
    const SpeedConditionedSet as_bins = state_set ? dynamic : [&] {
      DynamicSet d;
      d.hybrid = true;
      d.model.bicycle.horizon = set.horizon();
      d.fixed = set;
      return SpeedConditionedSet::from_dynamic_set(std::move(d));
    }();
    const std::vector<float> zeros(trajectories.size(), 0.0f);
    summary["on_road"] = on_road_summary(a, as_bins, trajectories, speeds.empty() ? std::span<const float>(zeros)
                                                                                  : std::span<const float>(speeds));
  }
  // 0 (not null) with no trajectories, as before the distribution was reported.
  summary["mean_nearest_distance_m"] = distance.count == 0 ? 0.0 : distance.mean_m;
  summary["nearest_distance_m"] = distance_json(distance);
  // Of the present state only the speed enters a dynamic set (as in `expand`).
  summary["state_used"] = state_set ? json::array({"speed"}) : json::array();
  summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_summary(summary);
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

// Flags shared by the dynamic, hybrid and curve subcommands: the model and the grid.
struct DynamicFlags {
  std::string states;
  double wheelbase_m = 2.8;
  double dt_s = 0.5;
  double step_s = 0.05;
  double max_steer_rad = 0.0;
  int knots_per_octave = 64;
  std::string grid;
  std::vector<double> segment_ends;
  std::size_t min_new = 1;
  std::size_t max_profiles = 0;
};

void add_dynamic_flags(CLI::App* c, DynamicFlags& f, bool states_required) {
  auto* states = c->add_option("--states", f.states,
                               "Present states [N, 3] (speed m/s, accel m/s^2, yaw rate rad/s) .npy");
  if (states_required) states->required();
  c->add_option("--wheelbase", f.wheelbase_m, "Wheelbase b, m")->capture_default_str();
  c->add_option("--dt", f.dt_s, "Seconds between output points")->capture_default_str();
  c->add_option("--step", f.step_s, "Internal integration step, s")->capture_default_str();
  c->add_option("--max-steer", f.max_steer_rad, "Steering angle limit, rad (0: none)")->capture_default_str();
  c->add_option("--knots-per-octave", f.knots_per_octave,
                "Speed knots: 1/n m/s apart below 2 m/s, n per octave above (power of two)")
      ->capture_default_str();
  c->add_option("--grid", f.grid,
                "Profile grid, m/s^2: lat=MIN:MAX:STEP,lon=MIN:MAX:STEP (default lat=-4:4:0.25,lon=-4:3:0.25)");
  c->add_option("--segment-ends", f.segment_ends,
                "Piecewise-constant profiles: segment ends in s, comma separated (default: one segment)")
      ->delimiter(',');
  c->add_option("--min-new", f.min_new, "Stop picking profiles that cover fewer new candidates")
      ->capture_default_str();
  c->add_option("--max-profiles", f.max_profiles, "At most this many profiles (0: no limit)");
}

// What the dynamic subcommands read and build from the flags, checked.
struct DynamicInput {
  TrajectorySet candidates;
  std::vector<float> speeds;
  std::vector<ControlProfile> profiles;
  DynamicCoverOptions options;
};

DynamicInput load_dynamic_input(const std::string& candidates_path, const DynamicFlags& f, bool quiet) {
  DynamicInput in;
  in.candidates = read_trajectory_set(candidates_path);
  if (in.candidates.empty()) throw InputError(located(candidates_path, "holds no trajectories"));
  in.candidates.check_finite(candidates_path);
  const io::NpyArray<float> states = io::read_npy_f32(f.states);
  if (states.shape.size() != 2 || states.shape[1] != 3) {
    throw InputError(located(f.states, "has shape " + io::shape_string(states.shape) +
                                           ", expected [N, 3] (speed, accel, yaw rate)"));
  }
  if (states.shape[0] != in.candidates.size()) {
    throw InputError(located(f.states, "holds " + std::to_string(states.shape[0]) + " states for " +
                                           std::to_string(in.candidates.size()) + " candidates in " +
                                           candidates_path));
  }
  in.speeds = speeds_from_states(states.values, in.candidates.size(), f.states);

  ControlGridOptions grid;
  if (!f.grid.empty()) {
    if (const std::string p = parse_control_grid(f.grid, grid); !p.empty()) throw InputError("--grid: " + p);
  }
  const double horizon_s = f.dt_s * static_cast<double>(in.candidates.horizon());
  if (f.segment_ends.empty()) {
    grid.segment_ends_s = {horizon_s};
  } else {
    grid.segment_ends_s = f.segment_ends;
  }
  if (const std::string p = grid.validate(); !p.empty()) throw InputError("--grid/--segment-ends: " + p);
  in.profiles = make_control_profiles(grid);

  DynamicSetModel& model = in.options.model;
  model.bicycle.wheelbase_m = f.wheelbase_m;
  model.bicycle.dt_s = f.dt_s;
  model.bicycle.horizon = in.candidates.horizon();
  model.bicycle.step_s = f.step_s;
  model.bicycle.max_steer_rad = f.max_steer_rad;
  model.speed_knots_per_octave = f.knots_per_octave;
  if (const std::string p = model.validate(); !p.empty()) {
    throw InputError("model flags (--wheelbase, --dt, --step, --max-steer, --knots-per-octave): " + p);
  }
  if (f.min_new < 1) throw InputError("--min-new: must be >= 1");
  in.options.min_new_candidates = f.min_new;
  in.options.max_profiles = f.max_profiles;
  in.options.show_progress = !quiet;
  return in;
}

struct DynamicArgs {
  std::string candidates, out;
  double epsilon = 0.0;
  DynamicFlags flags;
  bool quiet = false;
};

int run_dynamic(const DynamicArgs& a) {
  check_epsilons({a.epsilon}, "--epsilon");
  check_output_path(a.out, "--out");
  DynamicInput in = load_dynamic_input(a.candidates, a.flags, a.quiet);
  in.options.epsilon_m = a.epsilon;
  const DynamicCoverResult result = prune_profiles(in.candidates, in.speeds, in.profiles, in.options);
  const DynamicSet set = make_dynamic_set(in.profiles, result, in.options);
  write_dynamic_set(a.out, set);
  const double coverage = static_cast<double>(result.n_covered) / static_cast<double>(result.n_candidates);
  std::cerr << "dynamic set: " << set.size() << " of " << result.n_profiles << " profiles cover "
            << 100.0 * coverage << "% of " << result.n_candidates << " candidates at " << a.epsilon << " m\n";
  print_summary({{"k", set.size()},
                 {"n_profiles_grid", result.n_profiles},
                 {"n_candidates", result.n_candidates},
                 {"covered", result.n_covered},
                 {"coverage", coverage},
                 {"epsilon", a.epsilon},
                 {"pairs", result.pairs},
                 {"table_seconds", result.table_seconds},
                 {"relation_seconds", result.relation_seconds},
                 {"greedy_seconds", result.greedy_seconds},
                 {"seconds", result.seconds},
                 {"out", a.out}});
  return 0;
}

struct HybridArgs {
  std::string candidates, out;
  std::string order = "joint";
  double epsilon = 0.0;
  DynamicFlags flags;
  bool uncovered_only = false;
  bool allow_larger = false;
  bool keep_redundant = false;
  bool quiet = false;
};

int run_hybrid(const HybridArgs& a) {
  check_epsilons({a.epsilon}, "--epsilon");
  check_output_path(a.out, "--out");
  DynamicInput in = load_dynamic_input(a.candidates, a.flags, a.quiet);
  HybridSetOptions options;
  options.dynamic = in.options;
  options.dynamic.epsilon_m = a.epsilon;
  options.fixed_uncovered_only = a.uncovered_only;
  const auto order = parse_hybrid_order(a.order);
  if (!order) throw InputError("--order " + a.order + ": must be joint or profiles-first");
  options.order = *order;
  options.never_larger = !a.allow_larger;
  options.drop_redundant = !a.keep_redundant;
  const HybridSetResult result = build_hybrid_set(in.candidates, in.speeds, in.profiles, options);
  write_dynamic_set(a.out, result.set);
  const std::size_t n = in.candidates.size();
  // Every candidate is covered by a chosen profile or, failing that, by a fixed element
  // (both orders cover all candidates by construction; measured again by `coverage`).
  const std::size_t covered = result.dynamic.n_covered + (n - result.dynamic.n_covered);
  std::cerr << "hybrid set (" << result.built_by << "): " << result.set.profiles.size() << " profiles + "
            << result.set.fixed.size() << " fixed = " << result.set.size() << " at " << a.epsilon << " m\n";
  print_summary({{"k", result.set.size()},
                 {"order", a.order},
                 {"built_by", result.built_by},
                 {"k_dynamic", result.set.profiles.size()},
                 {"k_fixed", result.set.fixed.size()},
                 {"n_profiles_grid", result.dynamic.n_profiles},
                 {"n_candidates", n},
                 {"coverage_dynamic", static_cast<double>(result.dynamic.n_covered) / static_cast<double>(n)},
                 {"coverage", static_cast<double>(covered) / static_cast<double>(n)},
                 {"epsilon", a.epsilon},
                 {"dynamic_seconds", result.dynamic.seconds},
                 {"fixed_seconds", result.fixed_seconds},
                 {"seconds", result.seconds},
                 {"out", a.out}});
  return 0;
}

// Flags of the speed-conditioned sets: the bins, their overlap and merging.
struct SpeedFlags {
  std::vector<double> edges;  // empty: SpeedConditionedOptions' default
  std::size_t quantile_bins = 0;
  double overlap = SpeedConditionedOptions{}.overlap_mps;
  std::size_t min_candidates = SpeedConditionedOptions{}.min_candidates;
};

void add_speed_flags(CLI::App* c, SpeedFlags& f, const std::string& prefix) {
  c->add_option("--" + prefix + "edges", f.edges,
                "Speed bin edges, m/s, comma separated, increasing (default 1,2,...,16,18,20)")
      ->delimiter(',');
  c->add_option("--" + prefix + "quantile-bins", f.quantile_bins,
                "Instead of edges: this many bins of equal candidate counts (0: use the edges)");
  c->add_option("--" + prefix + "overlap", f.overlap, "Each bin is built from candidates this far beyond it, m/s")
      ->capture_default_str();
  c->add_option("--" + prefix + "min-candidates", f.min_candidates,
                "Bins with fewer candidates merge into a neighbour")
      ->capture_default_str();
}

SpeedConditionedOptions speed_options(const SpeedFlags& f) {
  SpeedConditionedOptions o;
  if (!f.edges.empty()) o.edges_mps = f.edges;
  o.quantile_bins = f.quantile_bins;
  o.overlap_mps = f.overlap;
  o.min_candidates = f.min_candidates;
  return o;
}

// Flags of the candidate augmentation (trajset/augment.hpp).
void add_augment_flags(CLI::App* c, AugmentOptions& a, const std::string& prefix) {
  c->add_flag("--" + prefix + "mirror", a.mirror, "Add every candidate mirrored left-right");
  c->add_option("--" + prefix + "scales", a.scales,
                "Add every candidate scaled by these factors (path and speed), comma separated")
      ->delimiter(',');
  c->add_option("--" + prefix + "rotations", a.rotations_deg,
                "Add every candidate rotated by these angles, degrees, comma separated")
      ->delimiter(',');
}

// The candidates and their speeds, augmented (only the speed enters the sets built here).
void augment_input(DynamicInput& in, const AugmentOptions& augment, const std::string& flags) {
  if (augment.empty()) return;
  if (const std::string p = augment.validate(); !p.empty()) throw InputError(flags + ": " + p);
  AugmentedSpeeds a = augment_with_speeds(in.candidates, in.speeds, augment);
  in.candidates = std::move(a.futures);
  in.speeds = std::move(a.speeds_mps);
}

struct SpeedArgs {
  std::string candidates, out, family = "fixed", order = "joint";
  double epsilon = 0.0;
  DynamicFlags flags;
  SpeedFlags speed;
  AugmentOptions augment;
  std::size_t min_gain = 1;
  std::size_t refine = 0;
  bool allow_larger = false;
  bool keep_redundant = false;
  bool quiet = false;
};

int run_speed(const SpeedArgs& a) {
  check_epsilons({a.epsilon}, "--epsilon");
  check_output_path(a.out, "--out");
  DynamicInput in = load_dynamic_input(a.candidates, a.flags, a.quiet);
  const std::size_t n_recorded = in.candidates.size();
  augment_input(in, a.augment, "--mirror/--scales/--rotations");
  SpeedConditionedOptions options = speed_options(a.speed);
  options.min_gain = a.min_gain;
  options.refine_iterations = a.refine;
  const auto family = parse_bin_family(a.family);
  if (!family) throw InputError("--family " + a.family + ": must be fixed or hybrid");
  options.family = *family;
  options.epsilon_m = a.epsilon;
  options.hybrid.dynamic = in.options;
  const auto order = parse_hybrid_order(a.order);
  if (!order) throw InputError("--order " + a.order + ": must be joint or profiles-first");
  options.hybrid.order = *order;
  options.hybrid.never_larger = !a.allow_larger;
  options.hybrid.drop_redundant = !a.keep_redundant;
  options.show_progress = !a.quiet;
  if (const std::string p = options.validate(); !p.empty()) {
    throw InputError("--edges/--quantile-bins/--overlap/--min-candidates/--min-gain: " + p);
  }
  const auto start = std::chrono::steady_clock::now();
  const SpeedConditionedSet set = build_speed_conditioned_set(in.candidates, in.speeds, in.profiles, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_speed_conditioned_set(a.out, set);
  // Elements per agent and coverage over the candidates as recorded, at their own speeds.
  const std::vector<std::size_t> recorded = [&] {
    std::vector<std::size_t> r(n_recorded);
    for (std::size_t i = 0; i < n_recorded; ++i) r[i] = i;
    return r;
  }();
  const std::span<const float> recorded_speeds(in.speeds.data(), n_recorded);
  const StateCoverage own = coverage_of_speed_conditioned_set(set, in.candidates.subset(recorded), recorded_speeds,
                                                              {a.epsilon}, Metric::kMax, false);
  json sizes = json::array(), dynamic = json::array();
  for (const DynamicSet& b : set.bins) {
    sizes.push_back(b.size());
    dynamic.push_back(b.profiles.size());
  }
  std::cerr << "speed-conditioned set: " << set.bins.size() << " bins, " << own.mean_elements
            << " elements per agent on average (at most " << own.max_elements << ")\n";
  print_summary({{"family", a.family},
                 {"bins", set.bins.size()},
                 {"edges_mps", set.edges_mps},
                 {"bin_sizes", sizes},
                 {"bin_dynamic", dynamic},
                 {"elements_per_agent", {{"mean", own.mean_elements}, {"max", own.max_elements}}},
                 {"coverage", own.covered.front()},
                 {"n_candidates", n_recorded},
                 {"n_built_from", in.candidates.size()},
                 {"epsilon", a.epsilon},
                 {"min_gain", a.min_gain},
                 {"refine", a.refine},
                 {"overlap_mps", set.overlap_mps},
                 {"seconds", seconds},
                 {"out", a.out}});
  return 0;
}

struct ExpandArgs {
  std::string set, out;
  double speed = 0.0, accel = 0.0, yaw_rate = 0.0;
};

int run_expand(const ExpandArgs& a) {
  if (!std::isfinite(a.speed) || a.speed < 0.0) {
    throw InputError("--speed: " + std::to_string(a.speed) + " must be a finite speed >= 0 m/s");
  }
  if (!std::isfinite(a.accel)) throw InputError("--accel: must be finite");
  if (!std::isfinite(a.yaw_rate)) throw InputError("--yaw-rate: must be finite");
  check_output_path(a.out, "--out");
  const auto start = std::chrono::steady_clock::now();
  const SpeedConditionedSet file_set = read_speed_conditioned_set(a.set);
  const std::size_t bin = file_set.bin_index(a.speed);
  const DynamicSet& set = file_set.bins[bin];  // the whole set unless it is speed-conditioned
  const TrajectorySet expanded = set.materialise(a.speed);
  write_trajectory_set_npy(a.out, expanded);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_summary({{"k", expanded.size()},
                 {"k_dynamic", set.profiles.size()},
                 {"k_fixed", set.fixed.size()},
                 {"horizon", expanded.horizon()},
                 {"kind", file_set.bins.size() > 1 ? "speed_conditioned" : (set.hybrid ? "hybrid" : "dynamic")},
                 {"bin", bin},
                 {"speed", a.speed},
                 // The profiles are the controls over the horizon: of the present state
                 // only the speed enters the bicycle model (accel and yaw rate are echoed).
                 {"state_used", {"speed"}},
                 {"accel", a.accel},
                 {"yaw_rate", a.yaw_rate},
                 {"seconds", seconds},
                 {"out", a.out}});
  return 0;
}

struct CurveArgs {
  std::string candidates, out, png;
  std::vector<double> epsilons;
  DynamicFlags flags;
  bool keep_redundant = false;
  bool quiet = false;
};

void write_curve_png(const std::string& path, const json& summary, std::size_t n_candidates) {
  std::vector<viz::LineSeries> series;
  const std::vector<double> eps = summary.at("epsilon").get<std::vector<double>>();
  series.push_back({"fixed", eps, summary.at("fixed").get<std::vector<double>>(), std::nullopt, true, false});
  if (summary.contains("hybrid")) {
    series.push_back({"hybrid, profiles first (paper)", eps, summary.at("hybrid").get<std::vector<double>>(),
                      std::nullopt, true, false});
    series.push_back({"  of which dynamic", eps, summary.at("hybrid_dynamic").get<std::vector<double>>(),
                      std::nullopt, true, true});
  }
  if (summary.contains("joint")) {
    series.push_back({"hybrid, joint greedy", eps, summary.at("joint").get<std::vector<double>>(), std::nullopt,
                      true, false});
  }
  viz::LinePlotOptions options;
  options.title = "Trajectories needed for 100% coverage of " + std::to_string(n_candidates) + " candidates";
  options.x_label = "epsilon, max point-wise L2 distance (m)";
  options.y_label = "number of trajectories";
  viz::draw_line_plot(series, options).save_png(path);
}

struct GeneralizationArgs {
  std::string train, test, test_states, out, png;
  std::vector<double> epsilons{1.0, 2.0, 3.0, 4.0, 5.0, 8.0};
  std::vector<double> at{1.0, 2.0, 4.0};
  std::vector<std::string> families{"fixed", "dynamic", "hybrid", "hybrid_profiles_first"};
  DynamicFlags flags;  // --states: the train futures' states
  SpeedFlags speed;    // of the speed_* families
  AugmentOptions augment;
  std::size_t min_gain = 1;
  std::size_t refine = 0;
  bool ceiling = false;
  // --test-tokens: the test futures' agents; every set is also measured narrowed to the
  // drivable area at each agent's pose (eval/on_road_set.hpp).
  std::string test_tokens, dataroot, version = "v1.0-mini";
  bool quiet = false;
};

// "%g" of a distance: 2 -> "2", 2.5 -> "2.5".
std::string format_distance(double m) {
  char d[32];
  std::snprintf(d, sizeof d, "%g", m);
  return d;
}

// PATH.png -> PATH_at2m.png: one figure per distance of --at.
std::string png_at(const std::string& png, double at_m) {
  const std::filesystem::path p(png);
  return (p.parent_path() / (p.stem().string() + "_at" + format_distance(at_m) + "m" + p.extension().string()))
      .string();
}

// Coverage of the held-out futures at `at_m` against elements per agent, one curve per
// family (its points the build epsilons, ascending).
void write_generalization_png(const std::string& path, const GeneralizationReport& r, std::size_t at_index) {
  std::vector<viz::LineSeries> series;
  std::vector<std::string> families;
  for (const GeneralizationRow& row : r.rows) {
    if (std::find(families.begin(), families.end(), row.family) == families.end()) families.push_back(row.family);
  }
  // One curve of (elements per agent, coverage) points, drawn in order of elements; none
  // when no row of the family has them.
  const auto add_curve = [&](const std::string& family, const std::string& label, bool narrowed) {
    std::vector<std::pair<double, double>> points;
    for (const GeneralizationRow& row : r.rows) {
      if (row.family != family) continue;
      if (!narrowed) points.emplace_back(row.mean_elements, row.coverage[at_index]);
      if (narrowed && row.narrowed) points.emplace_back(row.narrowed->mean_elements, row.narrowed->coverage[at_index]);
    }
    if (points.empty()) return;
    std::sort(points.begin(), points.end());
    viz::LineSeries s;
    s.label = label;
    for (const auto& [x, y] : points) {
      s.x.push_back(x);
      s.y.push_back(y);
    }
    series.push_back(std::move(s));
  };
  for (const std::string& family : families) add_curve(family, family, false);
  // The same sets narrowed to the road (--test-tokens).
  for (const std::string& family : families) add_curve(family, family + ", on the road", true);
  if (r.ceiling && !r.rows.empty()) {  // dashed, across the families' range of sizes
    double lo = r.rows.front().mean_elements, hi = lo;
    for (const GeneralizationRow& row : r.rows) {
      lo = std::min({lo, row.mean_elements, row.narrowed ? row.narrowed->mean_elements : lo});
      hi = std::max(hi, row.mean_elements);
    }
    for (const auto& [label, values] : {std::pair{"every candidate an element", &r.ceiling->all},
                                        std::pair{"every candidate of the agent's speed bin", &r.ceiling->speed_bin}}) {
      viz::LineSeries s;
      s.label = label;
      s.x = {lo, hi};
      s.y = {(*values)[at_index], (*values)[at_index]};
      s.markers = false;
      s.dashed = true;
      series.push_back(std::move(s));
    }
  }
  viz::LinePlotOptions options;
  const std::string at = format_distance(r.at_m[at_index]);
  // Short enough for the 800 px width with six-digit counts.
  options.title = std::string("Held-out coverage at ") + at + " m: " + std::to_string(r.n_test) +
                  " futures, sets from " + std::to_string(r.n_train) +
                  (r.n_built_from != r.n_train ? " (augmented " + std::to_string(r.n_built_from) + ")" : "");
  options.x_label = "elements per agent";
  options.y_label = "fraction of held-out futures within " + at + " m";
  options.legend_at = "lower right";
  viz::draw_line_plot(series, options).save_png(path);
}

int run_generalization(const GeneralizationArgs& a) {
  check_epsilons(a.epsilons, "--epsilons");
  check_agent_place_flags("--test-tokens", a.test_tokens, a.dataroot);
  check_epsilons(a.at, "--at");
  if (!a.out.empty()) check_output_path(a.out, "--out");
  if (!a.png.empty()) {
    check_pictures_available("--png");
    for (double at : a.at) check_output_path(png_at(a.png, at), "--png");
  }
  const DynamicInput train = load_dynamic_input(a.train, a.flags, a.quiet);
  DynamicFlags test_flags = a.flags;
  test_flags.states = a.test_states;
  const DynamicInput test = load_dynamic_input(a.test, test_flags, /*quiet=*/true);
  if (test.candidates.horizon() != train.candidates.horizon()) {
    throw InputError(located(a.test, "has " + std::to_string(test.candidates.horizon()) + " points per future, " +
                                         a.train + " " + std::to_string(train.candidates.horizon())));
  }
  GeneralizationOptions options;
  options.build_epsilons_m = a.epsilons;
  options.at_m = a.at;
  options.families = a.families;
  options.model = train.options.model;
  options.speed = speed_options(a.speed);
  options.augment = a.augment;
  options.min_gain = a.min_gain;
  options.refine_iterations = a.refine;
  options.candidate_ceiling = a.ceiling;
  options.speed.hybrid.dynamic.min_new_candidates = train.options.min_new_candidates;
  options.speed.hybrid.dynamic.max_profiles = train.options.max_profiles;
  options.show_progress = !a.quiet;
  if (const std::string p = options.validate(); !p.empty()) {
    throw InputError("--families/--epsilons/--at/--speed-*/--augment-*/--min-gain/--refine: " + p);
  }
  AgentPlaces places;
  if (!a.test_tokens.empty()) {
    places = load_agent_places(a.test_tokens, test.candidates.size(), a.test, a.dataroot, a.version);
    options.narrow = [&](const SpeedConditionedSet& set) {
      const eval::OnRoadSetCoverage c = eval::on_road_set_coverage(set, test.candidates, test.speeds, places.frames,
                                                                   places.areas, a.at, false);
      return NarrowedCoverage{c.mean_kept, c.max_kept, c.covered};
    };
  }
  const GeneralizationReport r =
      held_out_coverage(train.candidates, train.speeds, test.candidates, test.speeds, train.profiles, options);
  // {"1": c1, "2": c2, ...}: a value per distance of --at, keyed by the distance.
  const auto by_distance = [&](const std::vector<double>& values) {
    json out = json::object();
    for (std::size_t i = 0; i < r.at_m.size(); ++i) out[format_distance(r.at_m[i])] = values[i];
    return out;
  };
  json rows = json::array();
  for (const GeneralizationRow& row : r.rows) {
    rows.push_back({{"family", row.family},
                    {"build_epsilon_m", row.build_epsilon_m},
                    {"elements_per_agent", row.mean_elements},
                    {"elements_per_agent_max", row.elements},
                    {"elements_dynamic", row.elements_dynamic},
                    {"bins", row.bins},
                    {"held_out_coverage", by_distance(row.coverage)},
                    {"train_coverage", row.train_coverage},
                    {"build_seconds", row.build_seconds}});
    if (row.narrowed) {
      rows.back()["on_road"] = {{"elements_per_agent", row.narrowed->mean_elements},
                                {"elements_per_agent_max", row.narrowed->max_elements},
                                {"held_out_coverage", by_distance(row.narrowed->coverage)}};
    }
  }
  json summary = {{"command", "trajset generalization"},
                  {"train", a.train},
                  {"test", a.test},
                  {"n_train", r.n_train},
                  {"n_built_from", r.n_built_from},
                  {"augment", {{"mirror", a.augment.mirror}, {"scales", a.augment.scales},
                               {"rotations_deg", a.augment.rotations_deg}}},
                  {"min_gain", a.min_gain},
                  {"refine", a.refine},
                  {"n_test", r.n_test},
                  {"n_profiles_grid", r.n_profiles_grid},
                  {"at_m", r.at_m},
                  {"rows", rows}};
  if (r.ceiling) {
    summary["candidate_ceiling"] = {{"all", by_distance(r.ceiling->all)},
                                    {"speed_bin", by_distance(r.ceiling->speed_bin)},
                                    {"speed_bins", r.ceiling->speed_bins},
                                    {"seconds", r.ceiling->seconds}};
  }
  if (!a.png.empty()) {
    json pngs = json::array();
    for (std::size_t i = 0; i < r.at_m.size(); ++i) {
      write_generalization_png(png_at(a.png, r.at_m[i]), r, i);
      pngs.push_back(png_at(a.png, r.at_m[i]));
    }
    summary["png"] = pngs;
  }
  if (!a.out.empty()) io::write_text_atomic(a.out, summary.dump(2) + "\n");
  print_summary(summary);
  return 0;
}

int run_curve(const CurveArgs& a) {
  check_epsilons(a.epsilons, "--epsilons");
  if (!a.out.empty()) check_output_path(a.out, "--out");
  if (!a.png.empty()) {
    check_pictures_available("--png");
    check_output_path(a.png, "--png");
  }
  json summary;
  if (a.flags.states.empty()) {
    const TrajectorySet candidates = read_trajectory_set(a.candidates);
    if (candidates.empty()) throw InputError(located(a.candidates, "holds no trajectories"));
    const std::vector<CurvePoint> curve = fixed_cover_curve(candidates, a.epsilons, !a.quiet);
    json sizes = json::array(), seconds = json::array();
    for (const CurvePoint& p : curve) {
      sizes.push_back(p.set_size);
      seconds.push_back(p.seconds);
      std::cerr << "epsilon " << p.epsilon_m << " m: " << p.set_size << " trajectories\n";
    }
    summary = {{"epsilon", a.epsilons},
               {"fixed", sizes},
               {"seconds", seconds},
               {"n_candidates", candidates.size()}};
  } else {
    const DynamicInput in = load_dynamic_input(a.candidates, a.flags, a.quiet);
    HybridSetOptions options;
    options.dynamic = in.options;
    options.drop_redundant = !a.keep_redundant;
    const std::vector<HybridCurvePoint> curve =
        hybrid_cover_curve(in.candidates, in.speeds, in.profiles, a.epsilons, options);
    json fixed = json::array(), seconds = json::array(), hybrid = json::array(), dyn = json::array(),
         hyb_fixed = json::array(), dyn_cov = json::array(), hyb_seconds = json::array(), joint = json::array(),
         joint_dyn = json::array(), joint_fixed = json::array(), joint_seconds = json::array(),
         joint_dropped = json::array();
    for (const HybridCurvePoint& p : curve) {
      fixed.push_back(p.fixed_size);
      seconds.push_back(p.fixed_seconds);
      hybrid.push_back(p.hybrid_size);
      dyn.push_back(p.hybrid_dynamic);
      hyb_fixed.push_back(p.hybrid_fixed);
      dyn_cov.push_back(p.dynamic_coverage);
      hyb_seconds.push_back(p.hybrid_seconds);
      joint.push_back(p.joint_size);
      joint_dyn.push_back(p.joint_dynamic);
      joint_fixed.push_back(p.joint_fixed);
      joint_seconds.push_back(p.joint_seconds);
      joint_dropped.push_back(p.joint_dropped);
      std::cerr << "epsilon " << p.epsilon_m << " m: fixed " << p.fixed_size << ", hybrid (profiles first) "
                << p.hybrid_size << " = " << p.hybrid_fixed << " fixed + " << p.hybrid_dynamic
                << " dynamic, joint " << p.joint_size << " = " << p.joint_fixed << " fixed + " << p.joint_dynamic
                << " dynamic\n";
    }
    summary = {{"epsilon", a.epsilons},
               {"fixed", fixed},
               {"seconds", seconds},
               {"hybrid", hybrid},
               {"hybrid_dynamic", dyn},
               {"hybrid_fixed", hyb_fixed},
               {"dynamic_coverage", dyn_cov},
               {"hybrid_seconds", hyb_seconds},
               {"joint", joint},
               {"joint_dynamic", joint_dyn},
               {"joint_fixed", joint_fixed},
               {"joint_seconds", joint_seconds},
               {"joint_dropped", joint_dropped},
               {"n_profiles_grid", in.profiles.size()},
               {"n_candidates", in.candidates.size()}};
  }
  if (!a.png.empty()) write_curve_png(a.png, summary, summary.at("n_candidates").get<std::size_t>());
  if (!a.out.empty()) io::write_text_atomic(a.out, summary.dump(2) + "\n");
  print_summary(summary);
  return 0;
}

struct PlotArgs {
  std::string set, out, title;
  double speed = -1.0;
  int width = 640, height = 720;
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

int run_plot(const PlotArgs& a) {
  check_pictures_available("trajset plot");
  check_output_path(a.out, "--out");
  viz::TrajectoryPictureOptions options;
  options.width_px = a.width;
  options.height_px = a.height;
  if (const std::string p = options.validate(); !p.empty()) throw InputError("--width/--height: " + p);
  json summary = {{"out", a.out}, {"set", a.set}};
  TrajectorySet dynamic_part, fixed_part;
  std::vector<viz::TrajectoryGroup> groups;
  std::string title = a.title;
  if (ends_with(a.set, ".json")) {
    if (!(a.speed >= 0.0) || !std::isfinite(a.speed)) {
      throw InputError("--speed: a dynamic or hybrid set needs the agent's speed (>= 0 m/s) to be drawn");
    }
    const SpeedConditionedSet file_set = read_speed_conditioned_set(a.set);
    const DynamicSet& set = file_set.bins[file_set.bin_index(a.speed)];  // the speed's bin
    const TrajectorySet all = set.materialise(a.speed);
    std::vector<std::size_t> dyn(set.profiles.size()), fix(set.fixed.size());
    for (std::size_t i = 0; i < dyn.size(); ++i) dyn[i] = i;
    for (std::size_t i = 0; i < fix.size(); ++i) fix[i] = dyn.size() + i;
    dynamic_part = all.subset(dyn);
    fixed_part = all.subset(fix);
    groups.push_back({&dynamic_part, "dynamic (" + std::to_string(dyn.size()) + ")", viz::colors::kBlue, 1.0, 0.6, false});
    if (!fix.empty()) {
      groups.push_back({&fixed_part, "fixed (" + std::to_string(fix.size()) + ")", viz::colors::kOrange, 1.0, 0.6, false});
    }
    if (title.empty()) {
      char speed[32];
      std::snprintf(speed, sizeof speed, "%.1f", a.speed);
      title = std::string(set.hybrid ? "hybrid" : "dynamic") + " set, " + std::to_string(set.size()) +
              " trajectories at " + speed + " m/s";
    }
    summary["k"] = set.size();
    summary["speed"] = a.speed;
  } else {
    dynamic_part = read_trajectory_set(a.set);
    if (dynamic_part.empty()) throw InputError(located(a.set, "holds no trajectories"));
    groups.push_back({&dynamic_part, "", std::nullopt, 1.0, 0.7, false});
    if (title.empty()) title = "fixed set, " + std::to_string(dynamic_part.size()) + " trajectories";
    summary["k"] = dynamic_part.size();
  }
  options.title = title;
  viz::draw_trajectory_sets(groups, options).save_png(a.out);
  summary["width"] = a.width;
  summary["height"] = a.height;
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
    c->add_option("--set", args->set, "Trajectory set (.npy | .pkl) or dynamic/hybrid set (.json)")->required();
    c->add_option("--trajectories", args->trajectories, "Held-out trajectories [N, T, 2] .npy")
        ->required();
    c->add_option("--states", args->states,
                  "States [N, 3] (speed m/s, accel, yaw rate) of the trajectories .npy: needed for a .json set, "
                  "which is materialised at each trajectory's speed (checked and ignored for a fixed set)");
    c->add_option("--epsilon", args->epsilons, "Tolerance(s) in m, comma separated")
        ->required()
        ->delimiter(',');
    c->add_option("--metric", args->metric, "max | mean | rms point-wise L2 distance")
        ->capture_default_str();
    add_agent_place_flags(c, "--on-road-tokens", "trajectory", "the set", "(\"on_road\")", args->on_road_tokens,
                          args->dataroot, args->version);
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
    CLI::App* c = trajset->add_subcommand(
        "curve", "Set size versus epsilon: fixed, and with --states hybrid (paper Fig. 5)");
    c->add_option("--candidates", args->candidates, "Candidate trajectories (.npy | .pkl)")
        ->required();
    c->add_option("--epsilons", args->epsilons, "Tolerances in m, comma separated")
        ->required()
        ->delimiter(',');
    c->add_option("--out", args->out, "Curve JSON");
    c->add_option("--png", args->png, "Plot of the curve (PNG)");
    add_dynamic_flags(c, args->flags, /*states_required=*/false);
    c->add_flag("--keep-redundant", args->keep_redundant,
                "The joint hybrid keeps the greedy's picks that later picks made redundant");
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_curve(*args); }; });
  }
  {
    auto args = std::make_shared<GeneralizationArgs>();
    CLI::App* c = trajset->add_subcommand(
        "generalization",
        "Held-out protocol: build every set family from train futures, measure coverage of test futures");
    c->add_option("--train", args->train, "Train futures [N, T, 2] (.npy | .pkl): the sets are built from them")
        ->required();
    c->add_option("--test", args->test, "Held-out futures [M, T, 2] from other scenes or places")->required();
    c->add_option("--test-states", args->test_states, "States [M, 3] of the held-out futures (.npy)")->required();
    c->add_option("--epsilons", args->epsilons, "Build tolerances, m, comma separated")
        ->delimiter(',')
        ->capture_default_str();
    c->add_option("--at", args->at, "Coverage measured within these distances, m, comma separated")
        ->delimiter(',')
        ->capture_default_str();
    c->add_option("--families", args->families,
                  "fixed, dynamic, hybrid, hybrid_profiles_first, speed_fixed, speed_hybrid (comma separated)")
        ->delimiter(',')
        ->capture_default_str();
    add_speed_flags(c, args->speed, "speed-");
    add_augment_flags(c, args->augment, "augment-");
    c->add_option("--min-gain", args->min_gain,
                  "fixed, speed_fixed: stop each greedy when a pick covers fewer new train futures")
        ->capture_default_str();
    c->add_option("--refine", args->refine,
                  "fixed, speed_fixed: move each element to the mean of the train futures it covers, N iterations")
        ->capture_default_str();
    c->add_flag("--ceiling", args->ceiling,
                "Also the coverage with every candidate an element, and with every candidate of the agent's speed "
                "bin: what no unrefined fixed or speed_fixed set can exceed");
    add_agent_place_flags(c, "--test-tokens", "test future", "every set",
                          "(\"on_road\" in each row; drawn as '<family>, on the road')", args->test_tokens,
                          args->dataroot, args->version);
    c->add_option("--out", args->out, "Report JSON");
    c->add_option("--png", args->png, "Figures: PATH_at<d>m.png for each distance of --at");
    add_dynamic_flags(c, args->flags, /*states_required=*/true);
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_generalization(*args); }; });
  }
  {
    auto args = std::make_shared<SpeedArgs>();
    CLI::App* c = trajset->add_subcommand(
        "speed", "Speed-conditioned set: a fixed cover or a hybrid per speed bin (beyond the paper)");
    c->add_option("--candidates", args->candidates, "Candidate trajectories [N, T, 2] (.npy | .pkl)")->required();
    c->add_option("--epsilon", args->epsilon, "Tolerance of the max point-wise L2 distance, m")->required();
    c->add_option("--family", args->family, "What each bin holds: fixed | hybrid")->capture_default_str();
    c->add_option("--order", args->order, "Hybrid bins: joint | profiles-first")->capture_default_str();
    c->add_flag("--allow-larger", args->allow_larger, "Hybrid bins: keep the joint greedy even when larger");
    c->add_flag("--keep-redundant", args->keep_redundant,
                "Hybrid bins: keep the joint greedy's picks that later picks made redundant");
    c->add_option("--out", args->out, "Set JSON (covernet.speed_conditioned_set)")->required();
    add_speed_flags(c, args->speed, "");
    add_augment_flags(c, args->augment, "");
    c->add_option("--min-gain", args->min_gain, "Fixed bins: stop when a pick covers fewer new candidates")
        ->capture_default_str();
    c->add_option("--refine", args->refine,
                  "Fixed bins: move each element to the mean of the candidates it covers, N iterations "
                  "(beyond the paper; the bins then no longer cover every candidate)")
        ->capture_default_str();
    add_dynamic_flags(c, args->flags, /*states_required=*/true);
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_speed(*args); }; });
  }
  {
    auto args = std::make_shared<DynamicArgs>();
    CLI::App* c = trajset->add_subcommand(
        "dynamic", "Dynamic set: control profiles pruned by greedy cover (paper §3.3)");
    c->add_option("--candidates", args->candidates, "Candidate trajectories [N, T, 2] (.npy | .pkl)")
        ->required();
    c->add_option("--epsilon", args->epsilon, "Tolerance of the max point-wise L2 distance, m")
        ->required();
    add_dynamic_flags(c, args->flags, /*states_required=*/true);
    c->add_option("--out", args->out, "Output set (JSON: profiles and model)")->required();
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_dynamic(*args); }; });
  }
  {
    auto args = std::make_shared<HybridArgs>();
    CLI::App* c = trajset->add_subcommand(
        "hybrid", "Hybrid set: dynamic profiles plus a fixed cover of what they miss");
    c->add_option("--candidates", args->candidates, "Candidate trajectories [N, T, 2] (.npy | .pkl)")
        ->required();
    c->add_option("--epsilon", args->epsilon, "Tolerance of the max point-wise L2 distance, m")
        ->required();
    add_dynamic_flags(c, args->flags, /*states_required=*/true);
    c->add_flag("--uncovered-only", args->uncovered_only,
                "profiles-first: the fixed part picks only uncovered candidates");
    c->add_option("--order", args->order,
                  "joint: one greedy over profiles and fixed elements (default); profiles-first: the paper's "
                  "order, profiles then a fixed cover of what they miss")
        ->capture_default_str();
    c->add_flag("--allow-larger", args->allow_larger,
                "joint: keep the joint greedy's set even when the profiles-first hybrid or the fixed cover is "
                "smaller (by default the smallest of the three is written)");
    c->add_flag("--keep-redundant", args->keep_redundant,
                "joint: keep the greedy's picks that later picks made redundant (by default they are dropped, a "
                "reverse delete)");
    c->add_option("--out", args->out, "Output set (JSON: profiles, model, fixed part)")->required();
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_hybrid(*args); }; });
  }
  {
    auto args = std::make_shared<ExpandArgs>();
    CLI::App* c = trajset->add_subcommand(
        "expand", "Materialise a dynamic or hybrid set for an agent state as [K, T, 2] .npy");
    c->add_option("--set", args->set, "Dynamic or hybrid set (JSON)")->required();
    c->add_option("--speed", args->speed, "Agent speed, m/s")->required();
    c->add_option("--accel", args->accel, "Longitudinal acceleration, m/s^2 (not used by the model)");
    c->add_option("--yaw-rate", args->yaw_rate, "Yaw rate, rad/s (not used by the model)");
    c->add_option("--out", args->out, "Output set [K, T, 2] float32 .npy")->required();
    c->callback([&action, args] { action = [args] { return run_expand(*args); }; });
  }
  {
    auto args = std::make_shared<PlotArgs>();
    CLI::App* c = trajset->add_subcommand("plot", "Picture of a trajectory set in the agent frame (PNG)");
    c->add_option("--set", args->set, "Trajectory set (.npy | .pkl | dynamic/hybrid .json)")->required();
    c->add_option("--speed", args->speed, "Agent speed, m/s (needed for a .json set)");
    c->add_option("--title", args->title, "Title (default: kind and size)");
    c->add_option("--width", args->width, "Width, px")->capture_default_str();
    c->add_option("--height", args->height, "Height, px")->capture_default_str();
    c->add_option("--out", args->out, "Output PNG")->required();
    c->callback([&action, args] { action = [args] { return run_plot(*args); }; });
  }
}

}  // namespace covernet::cli
