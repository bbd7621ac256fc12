#include "covernet/experiment/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/core/even_spread.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/data/nuscenes/futures.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/data/nuscenes/split_samples.hpp"
#include "covernet/eval/bootstrap.hpp"
#include "covernet/eval/on_road_first.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/experiment/learned.hpp"
#include "covernet/experiment/report.hpp"
#include "covernet/experiment/stage.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/predict/physics.hpp"
#include "covernet/predict/submission.hpp"
#include "covernet/synth/dataroot.hpp"
#include "covernet/train/checkpoint.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/distance.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/hybrid_set.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/viz/canvas.hpp"

namespace covernet::experiment {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using nlohmann::json;

std::string ExperimentOptions::validate() const {
  if (run_dir.empty()) return "run_dir = \"\": must be given";
  if (std::string problem = distributed.validate(); !problem.empty()) return "distributed." + problem;
  if (!(follower_wait_s >= 0.0)) return "follower_wait_s = " + std::to_string(follower_wait_s) + ": must be >= 0";
  return "";
}

bool built_with_training() { return learned_models_available(); }

namespace {

// Where the data of the study live once the data stage has run.
struct DataInfo {
  fs::path dataroot;  // absolute
  std::string version, train_split, select_split, val_split;
};

// The version of each stage's algorithm, part of its hashed inputs: raise one whenever
// what that stage computes changes, so that an old RUN_DIR reruns it (and what follows)
// rather than reusing what the old algorithm made.
//   set 2: coverage at epsilon compares in float32 (trajset::coverage_at), as the cover.
//   set 3: hybrid sets by the joint greedy (the smallest of it, profiles-first and fixed).
//   curve 2: the joint hybrid's sizes too.
//   report 4: names the fitted, the selection and the evaluation split.
//   eval 2: rows carry a bootstrap interval over agents per metric (ci95), per_agent.json.
struct StageAlgorithm {
  const char* family;
  int version;
};
constexpr StageAlgorithm kStageAlgorithms[] = {{"data", 1}, {"futures", 1}, {"set", 3},   {"curve", 2},
                                               {"train", 1}, {"eval", 2},    {"report", 4}};

// `inputs` with the version of the stage family's algorithm.
json versioned(json inputs, std::string_view family) {
  for (const StageAlgorithm& a : kStageAlgorithms) {
    if (family == a.family) {
      inputs["algorithm"] = a.version;
      return inputs;
    }
  }
  throw std::logic_error("experiment: no algorithm version for stage family " + std::string(family));
}

void maybe_fail(const ExperimentTestHooks& hooks, const std::string& stage) {
  if (hooks.fail_in_stage == stage) {
    throw std::runtime_error("experiment: stage " + stage + " interrupted (test hook fail_in_stage)");
  }
}

// The agent-frame futures of a split and each one's speed (RUN_DIR/sets/<split>_*.npy).
struct Futures;

// One training run of a model: its seed of training.seeds, or none (one run with
// training.seed; physics baselines).
using Run = std::optional<std::uint64_t>;

std::vector<Run> runs_of(const ModelEntry& m) {
  if (!m.learned() || m.seeds.empty()) return {std::nullopt};
  return std::vector<Run>(m.seeds.begin(), m.seeds.end());
}
bool per_seed(const ModelEntry& m) { return m.learned() && !m.seeds.empty(); }
// What a run adds to its stage names and folders: "" or "/seed<S>".
std::string run_suffix(const Run& run) { return run ? "/seed" + std::to_string(*run) : std::string(); }

// The table's metrics, keyed as a row names them.
std::vector<std::string> metric_keys(double hit_distance_m) {
  return {"minADE_1", "minADE_5", "minADE_10", "minADE_15", "FDE", "HitRate_5_" + format_number(hit_distance_m) + "m",
          "MissRate_5_2m", "OffRoadRate"};
}

// Each agent's value of every metric (the rows of the devkit's containers before their
// mean): {"tokens": [...], "<metric>": [...]} in the predictions' order; OffRoadRate only
// with drivable areas.
json per_agent_metrics(const eval::PredictorScore& score, std::span<const data::AgentSample> samples,
                       const eval::ScoreOptions& so, const eval::DrivableAreaLookup& areas, const std::string& d) {
  const eval::GroundTruthByToken truth = eval::ground_truth_of(samples, so.evaluation.timesteps);
  const auto& k_to_report = so.evaluation.k_to_report;
  const std::size_t k5 = std::find(k_to_report.begin(), k_to_report.end(), 5) - k_to_report.begin();
  json tokens = json::array(), ade1 = json::array(), ade5 = json::array(), ade10 = json::array(),
       ade15 = json::array(), fde = json::array(), hit = json::array(), miss = json::array(), off = json::array();
  for (const predict::Prediction& p : score.predictions) {
    const eval::GroundTruth& gt = truth.at(p.token());
    const eval::PredictionMetrics r = eval::evaluate_prediction(p, gt, so.evaluation, areas ? areas(gt.map_name) : nullptr);
    tokens.push_back(p.token());
    ade1.push_back(r.paper_min_ade_k.at(0));
    ade5.push_back(r.paper_min_ade_k.at(1));
    ade10.push_back(r.paper_min_ade_k.at(2));
    ade15.push_back(r.paper_min_ade_k.at(3));
    fde.push_back(r.paper_fde_1);
    hit.push_back(r.paper_hit);
    miss.push_back(r.miss_rate_k.at(k5));
    if (r.off_road_rate) off.push_back(*r.off_road_rate);
  }
  json out = {{"tokens", tokens}, {"minADE_1", ade1}, {"minADE_5", ade5}, {"minADE_10", ade10}, {"minADE_15", ade15},
              {"FDE", fde},       {"HitRate_5_" + d + "m", hit}, {"MissRate_5_2m", miss}};
  if (off.size() == tokens.size() && !off.empty()) out["OffRoadRate"] = off;
  return out;
}

// The 95 % percentile bootstrap interval over agents of each metric's mean (2000
// resamples, seed 0: the same interval on every rerun); metrics without values are left out.
json intervals_of(const json& per_agent, const std::vector<std::string>& keys) {
  json out = json::object();
  for (const std::string& key : keys) {
    if (!per_agent.contains(key)) continue;
    const auto values = per_agent.at(key).get<std::vector<double>>();
    if (values.empty()) continue;
    const eval::Interval i = eval::bootstrap_mean_interval(values);
    out[key] = {i.low, i.high};
  }
  return out;
}

// Per agent, each metric's mean over the runs (which evaluate the same agents).
json mean_per_agent(const std::vector<json>& runs, const std::vector<std::string>& keys, const std::string& stage) {
  json out = {{"tokens", runs.at(0).at("tokens")}};
  for (const json& r : runs) {
    if (r.at("tokens") != out.at("tokens")) {
      throw std::logic_error("experiment: " + stage + ": the runs of one model evaluated different agents");
    }
  }
  for (const std::string& key : keys) {
    if (!runs.at(0).contains(key)) continue;
    std::vector<double> sum(runs.at(0).at(key).size(), 0.0);
    for (const json& r : runs) {
      const auto values = r.at(key).get<std::vector<double>>();
      for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += values.at(i);
    }
    for (double& v : sum) v /= static_cast<double>(runs.size());
    out[key] = sum;
  }
  return out;
}

// The row of a model over its runs' rows: metric means (null when a run has none), their
// standard deviations, hit_rate_by_k averaged, the first run's predictions for Fig. 4.
json seeds_row(const std::vector<json>& rows, const std::vector<std::string>& keys) {
  json row = rows.at(0);
  json stds = json::object(), runs = json::array(), seeds = json::array();
  for (const std::string& key : keys) {
    std::vector<double> values;
    for (const json& r : rows) {
      if (r.at(key).is_number()) values.push_back(r.at(key).get<double>());
    }
    if (values.size() != rows.size()) {
      row[key] = nullptr;
      continue;
    }
    const eval::MeanStd ms = eval::mean_and_std(values);
    row[key] = ms.mean;
    stds[key] = ms.std;
  }
  std::vector<double> hits(rows.at(0).at("hit_rate_by_k").size(), 0.0);
  for (const json& r : rows) {
    const auto h = r.at("hit_rate_by_k").get<std::vector<double>>();
    for (std::size_t k = 0; k < hits.size(); ++k) hits[k] += h.at(k) / static_cast<double>(rows.size());
    json run = r;
    run.erase("hit_rate_by_k");
    seeds.push_back(r.at("seed"));
    runs.push_back(run);
  }
  row.erase("seed");
  row["hit_rate_by_k"] = hits;
  row["std"] = stds;
  row["seeds"] = seeds;
  row["runs"] = runs;
  return row;
}

class Experiment {
 public:
  Experiment(const ExperimentConfig& config, const ExperimentOptions& options, const ExperimentTestHooks& hooks)
      : config_(config),
        options_(options),
        hooks_(hooks),
        runner_(fs::absolute(options.run_dir), options.show_progress),
        rank_(options.distributed.rank) {}

  ExperimentResult run();

 private:
  const fs::path& run_dir() const { return runner_.run_dir(); }
  void select_models();
  void stage_data();
  std::string synth_data_stage(const std::string& stage, const DataConfig& d, const std::string& world,
                               const std::string& png, const std::string& field);
  void stage_entry_data(const ModelEntry& m);
  void train_model(const ModelEntry& m, std::set<std::string>& trained);
  void check_split_roles() const;
  void stage_futures();
  void stage_sets();
  std::vector<double> build_fixed_set(const SetSpec& spec, const Futures& train, const Futures& val, json& summary);
  std::vector<double> import_set(const SetSpec& spec, const Futures& val, json& summary);
  std::vector<double> build_speed_set(const SetSpec& spec, const Futures& train, const Futures& val, json& summary);
  std::vector<double> build_dynamic_set(const SetSpec& spec, const Futures& train, const Futures& val,
                                        json& summary);
  void stage_curve();
  void stage_train(const ModelEntry& m, const Run& run);
  void stage_eval(const ModelEntry& m, const Run& run);
  void stage_seeds_summary(const ModelEntry& m);
  void stage_report();

  const ns::Tables& tables() {
    if (!tables_) {
      ns::LoadOptions load;
      load.show_progress = options_.show_progress;
      tables_ = std::make_unique<ns::Tables>(ns::Tables::load(data_.dataroot, data_.version, load));
      helper_ = std::make_unique<ns::PredictHelper>(*tables_);
    }
    return *tables_;
  }
  const ns::PredictHelper& helper() {
    tables();
    return *helper_;
  }
  config::TrainConfig train_config(const ModelEntry& m, const Run& run) const;
  json train_inputs(const ModelEntry& m, const Run& run) const;
  json eval_inputs(const ModelEntry& m, const Run& run) const;
  json model_eval_inputs(const ModelEntry& m) const;  // the stage eval/<m> whose row is the model's
  std::size_t modes_of(const ModelEntry& m) const;
  json init_inputs(const ModelEntry& m, const Run& run) const;
  std::unique_ptr<predict::Predictor> predictor_of(const ModelEntry& m, const Run& run);

  const ExperimentConfig& config_;
  const ExperimentOptions& options_;
  const ExperimentTestHooks& hooks_;
  StageRunner runner_;
  DataInfo data_;
  std::vector<const ModelEntry*> selected_;
  std::string data_hash_, futures_hash_, curve_hash_;
  std::map<std::string, const StageResult*> sets_;  // set name -> its stage
  std::map<std::string, StageResult> previous_evals_;  // complete evals of unselected models
  std::unique_ptr<ns::Tables> tables_;
  std::unique_ptr<ns::PredictHelper> helper_;
  int rank_ = 0;
};

void Experiment::select_models() {
  std::set<std::string> wanted(options_.only.begin(), options_.only.end());
  for (const std::string& n : wanted) {
    if (!config_.find_model(n)) {
      std::string list;
      for (const ModelEntry& m : config_.models) list += (list.empty() ? "" : ", ") + m.name;
      throw InputError(located(config_.source, "'" + n + "' is not one of its models (" + list + ")"));
    }
  }
  for (const ModelEntry& m : config_.models) {
    if (wanted.empty() || wanted.count(m.name)) selected_.push_back(&m);
  }
  // Fail before any work when the build cannot run a selected model.
  for (const ModelEntry* m : selected_) {
    if (m->learned() && !learned_models_available()) {
      throw InputError(located(config_.source, "model '" + m->name + "' (kind " + std::string(config::name(m->kind)) +
                                                   "): this build of covernet has no libtorch (covernet_train "
                                                   "was not built), so learned models cannot run; rebuild with "
                                                   "libtorch-dev installed, or run only the physics baselines"));
    }
  }
}

// An entry's own world (ModelEntry::data): where it is (relative to RUN_DIR) and its data
// stage's hash, known without running it (the stage's inputs are the data block).
std::string entry_world(const ModelEntry& m) { return "data/models/" + m.name + "/world"; }
std::string entry_data_hash(const ModelEntry& m) { return json_hash(versioned(to_json(*m.data), "data")); }

// The built-in world of `d` generated into RUN_DIR/<world> (the stage `stage`, skipped
// when complete: generated once), an overview of its scene 0 at RUN_DIR/<png>; `field`
// names the config's data block in messages. Returns the stage's hash.
std::string Experiment::synth_data_stage(const std::string& stage, const DataConfig& d, const std::string& world,
                                         const std::string& png, const std::string& field) {
  const auto& r = runner_.run(stage, versioned(to_json(d), "data"), world, [&](bool) {
    synth::SynthOptions s;
    s.out = run_dir() / world;
    s.version = d.version;
    s.scenes = d.scenes;
    s.seed = d.seed;
    s.val_fraction = d.val_fraction;
    s.select_fraction = d.select_fraction;
    s.show_progress = options_.show_progress;
    // The overview is a picture: left out by a build without cairo.
    const bool overview = viz::pictures_available();
    if (overview) s.overview_png = run_dir() / png;
    if (const std::string p = s.validate(); !p.empty()) throw InputError(located(config_.source, field + ": " + p));
    const synth::SynthSummary sum = synth::generate_dataroot(s);
    maybe_fail(hooks_, stage);
    std::vector<std::string> outputs = {world + "/" + d.version + "/sample_annotation.json",
                                        world + "/maps/prediction/splits.json"};
    if (overview) outputs.push_back(png);
    return StageOutcome{outputs,
                        {{"dataroot", world},
                         {"scenes", sum.scenes},
                         {"train_scenes", sum.train_scenes},
                         {"select_scenes", sum.select_scenes},
                         {"val_scenes", sum.val_scenes},
                         {"train_samples", sum.train_samples},
                         {"select_samples", sum.select_samples},
                         {"val_samples", sum.val_samples},
                         {"annotations", sum.annotations}}};
  });
  return r.hash;
}

// An entry's own world (ModelEntry::data), for its training only: data/<entry>, into
// RUN_DIR/data/models/<entry>/world.
void Experiment::stage_entry_data(const ModelEntry& m) {
  if (!m.data) return;
  const std::string hash = synth_data_stage("data/" + m.name, *m.data, entry_world(m),
                                            "data/models/" + m.name + "/world_scene0.png",
                                            "model '" + m.name + "': data");
  if (hash != entry_data_hash(m)) throw std::logic_error("experiment: data/" + m.name + ": hash differs");
}

void Experiment::stage_data() {
  const DataConfig& d = config_.data;
  data_.version = d.version;
  data_.train_split = d.train_split;
  data_.select_split = d.select_split;
  data_.val_split = d.val_split;
  json inputs = versioned(to_json(d), "data");
  if (d.source == DataSource::kSynth) {
    data_.dataroot = run_dir() / "data" / "world";
    data_hash_ = synth_data_stage("data", d, "data/world", "data/world_scene0.png", "data");
  } else {
    fs::path root = options_.dataroot_override.empty() ? d.dataroot : options_.dataroot_override;
    if (root.empty()) {
      throw InputError(located(config_.source, "data.dataroot: not given (put it in the config, or give the experiment a dataroot)"));
    }
    if (!fs::is_directory(root / d.version)) {
      throw InputError(located(config_.source, "data: dataroot " + root.string() + " has no table folder " +
                                                   d.version + "/ (data.version)"));
    }
    data_.dataroot = fs::absolute(root);
    inputs["dataroot"] = data_.dataroot.string();
    const auto& r = runner_.run("data", inputs, "", [&](bool) {
      const auto train = ns::load_prediction_split(data_.dataroot, d.train_split, d.splits);
      const auto select = ns::load_prediction_split(data_.dataroot, d.select_split, d.splits);
      const auto val = ns::load_prediction_split(data_.dataroot, d.val_split, d.splits);
      maybe_fail(hooks_, "data");
      return StageOutcome{{},
                          {{"dataroot", data_.dataroot.string()},
                           {"train_samples", train.tokens.size()},
                           {"select_samples", select.tokens.size()},
                           {"val_samples", val.tokens.size()},
                           {"train_scenes", train.scenes.size()},
                           {"select_scenes", select.scenes.size()},
                           {"val_scenes", val.scenes.size()}}};
    });
    data_hash_ = r.hash;
  }
  // Again on every run, stage done or not: the dataroot's own lists (a splits.json, a
  // --dataroot override) may differ from what the config was checked against.
  check_split_roles();
}

// The split roles against the dataroot's scene lists (config/splits.hpp): the fitted, the
// selection and the evaluation split must not share scenes (selection and evaluation
// may when the config allows it).
void Experiment::check_split_roles() const {
  const DataConfig& d = config_.data;
  const config::SplitProblem p =
      config::split_roles_problem(d.split_roles(), config::dataroot_scene_resolver(data_.dataroot, d.splits));
  if (!p.empty()) {
    throw InputError(located(config_.source, "data." + p.field + ": " + p.what + " (in " + data_.dataroot.string() + ")"));
  }
}

void Experiment::stage_futures() {
  const json inputs = versioned({{"data", data_hash_}, {"horizon", 12}, {"future_s", 6.0}}, "futures");
  const auto& r = runner_.run("futures", inputs, "", [&](bool) {
    fs::create_directories(run_dir() / "sets");
    json summary = json::object();
    for (const auto& [split, prefix] : {std::pair{data_.train_split, std::string("train")},
                                        std::pair{data_.val_split, std::string("val")}}) {
      const auto tokens = ns::load_prediction_split(data_.dataroot, split, config_.data.splits).tokens;
      ns::FutureSetOptions fo;
      fo.show_progress = options_.show_progress;
      const ns::SplitFutures f = ns::collect_futures(helper(), tokens, fo);
      if (f.tokens.empty()) {
        throw InputError(data_.dataroot.string() + ": split " + split + " has no agent with a 6 s future");
      }
      io::write_npy(run_dir() / "sets" / (prefix + "_futures.npy"), {f.tokens.size(), f.horizon, 2}, f.futures);
      io::write_npy(run_dir() / "sets" / (prefix + "_states.npy"), {f.tokens.size(), 3}, f.states);
      summary[prefix] = {{"split", split}, {"n", f.tokens.size()}, {"skipped_short", f.skipped_short}};
      maybe_fail(hooks_, "futures");
    }
    return StageOutcome{{"sets/train_futures.npy", "sets/train_states.npy", "sets/val_futures.npy",
                         "sets/val_states.npy"},
                        summary};
  });
  futures_hash_ = r.hash;
}

struct Futures {
  trajset::TrajectorySet futures;
  std::vector<float> speeds;
};

Futures read_futures(const fs::path& run_dir, const std::string& prefix) {
  Futures f;
  f.futures = trajset::read_trajectory_set(run_dir / "sets" / (prefix + "_futures.npy"));
  const fs::path states_path = run_dir / "sets" / (prefix + "_states.npy");
  const io::NpyArray<float> states = io::read_npy_f32(states_path);
  f.speeds = trajset::speeds_from_states(states.values, f.futures.size(), states_path.string());
  return f;
}

std::vector<trajset::ControlProfile> control_profiles(const SetsConfig& sets, std::size_t horizon,
                                                      const std::string& where) {
  trajset::ControlGridOptions grid;
  if (!sets.control_grid.empty()) {
    if (const std::string p = trajset::parse_control_grid(sets.control_grid, grid); !p.empty()) {
      throw InputError(located(where, "sets.control_grid: " + p));
    }
  }
  grid.segment_ends_s = {0.5 * static_cast<double>(horizon)};
  return trajset::make_control_profiles(grid);
}

trajset::DynamicCoverOptions dynamic_options(double epsilon_m, std::size_t horizon, bool progress) {
  trajset::DynamicCoverOptions o;
  o.epsilon_m = epsilon_m;
  o.model.bicycle.horizon = horizon;
  o.show_progress = progress;
  return o;
}

// A fixed set (the greedy cover at spec's epsilon, or of at most spec.max_size elements)
// of the train futures, written to its file; returns each val future's distance to it.
std::vector<double> Experiment::build_fixed_set(const SetSpec& spec, const Futures& train, const Futures& val,
                                                json& summary) {
  trajset::FixedCoverOptions fo;
  std::vector<std::size_t> chosen;
  double eps = spec.epsilon_m;
  if (spec.max_size > 0) {
    fo.show_progress = false;
    trajset::SizedCoverResult sized = trajset::greedy_cover_of_size(train.futures, static_cast<std::size_t>(spec.max_size), fo);
    chosen = std::move(sized.chosen);
    eps = sized.epsilon_m;
  } else {
    fo.epsilon_m = eps;
    fo.show_progress = options_.show_progress;
    chosen = trajset::greedy_cover(train.futures, fo).chosen;
  }
  const trajset::TrajectorySet set = train.futures.subset(chosen);
  maybe_fail(hooks_, "set/" + spec.name);
  trajset::write_trajectory_set_npy(run_dir() / spec.file(), set);
  summary["epsilon_m"] = eps;
  summary["k"] = set.size();
  return trajset::nearest_elements(set, val.futures, trajset::Metric::kMax, false).distance_m;
}

// A dynamic or hybrid set pruned from the train futures, written to its file; returns each
// val future's distance to the set materialised at that future's own speed.
std::vector<double> Experiment::build_dynamic_set(const SetSpec& spec, const Futures& train, const Futures& val,
                                                  json& summary) {
  const std::size_t horizon = train.futures.horizon();
  const auto profiles = control_profiles(config_.sets, horizon, config_.source);
  trajset::DynamicSet set;
  if (spec.kind == SetKind::kDynamic) {
    auto o = dynamic_options(spec.epsilon_m, horizon, options_.show_progress);
    if (spec.max_size > 0) o.max_profiles = static_cast<std::size_t>(spec.max_size);
    const auto cover = trajset::prune_profiles(train.futures, train.speeds, profiles, o);
    set = trajset::make_dynamic_set(profiles, cover, o);
    summary["train_coverage"] = static_cast<double>(cover.n_covered) / static_cast<double>(cover.n_candidates);
  } else {
    trajset::HybridSetOptions ho;
    ho.dynamic = dynamic_options(spec.epsilon_m, horizon, options_.show_progress);
    ho.drop_redundant = !config_.sets.hybrid_keep_redundant;
    const trajset::HybridSetResult built = trajset::build_hybrid_set(train.futures, train.speeds, profiles, ho);
    set = built.set;
    summary["built_by"] = built.built_by;
    summary["train_coverage"] = 1.0;
  }
  maybe_fail(hooks_, "set/" + spec.name);
  trajset::write_dynamic_set(run_dir() / spec.file(), set);
  summary["epsilon_m"] = spec.epsilon_m;
  summary["k"] = set.size();
  summary["k_dynamic"] = set.profiles.size();
  summary["k_fixed"] = set.fixed.size();
  return trajset::nearest_in_dynamic_set(set, val.futures, val.speeds);
}

// A speed-conditioned set (sets.speed) of the train futures, augmented, written to its
// file; returns each val future's distance to the set of its own speed's bin at that speed.
std::vector<double> Experiment::build_speed_set(const SetSpec& spec, const Futures& train, const Futures& val,
                                                json& summary) {
  const SpeedSetsConfig& sp = config_.sets.speed;
  const std::size_t horizon = train.futures.horizon();
  const auto profiles = control_profiles(config_.sets, horizon, config_.source);
  const trajset::AugmentedSpeeds from = trajset::augment_with_speeds(train.futures, train.speeds, sp.augment);
  trajset::SpeedConditionedOptions o;
  o.family = *trajset::parse_bin_family(sp.family);  // checked when the config was read
  o.epsilon_m = spec.epsilon_m;
  o.min_gain = sp.min_gain;
  o.refine_iterations = sp.refine;
  o.hybrid.dynamic = dynamic_options(spec.epsilon_m, horizon, options_.show_progress);
  o.hybrid.drop_redundant = !config_.sets.hybrid_keep_redundant;
  o.show_progress = options_.show_progress;
  const trajset::SpeedConditionedSet set =
      trajset::build_speed_conditioned_set(from.futures, from.speeds_mps, profiles, o);
  maybe_fail(hooks_, "set/" + spec.name);
  trajset::write_speed_conditioned_set(run_dir() / spec.file(), set);
  const trajset::StateCoverage c = trajset::coverage_of_speed_conditioned_set(
      set, val.futures, val.speeds, config_.sets.coverage_epsilons_m, trajset::Metric::kMax, false);
  summary["kind"] = "speed_conditioned";
  summary["epsilon_m"] = spec.epsilon_m;
  summary["family"] = sp.family;
  summary["bins"] = set.bins.size();
  summary["n_built_from"] = from.futures.size();
  // K (the model's classes) is the largest bin; an agent gets its own bin's elements.
  summary["k"] = set.max_size();
  summary["elements_per_agent_mean"] = c.mean_elements;
  return c.nearest.distance_m;
}

// A set read from a file (published .pkl, any .npy, a set JSON), written into RUN_DIR in
// the study's own format; returns each val future's distance to it.
std::vector<double> Experiment::import_set(const SetSpec& spec, const Futures& val, json& summary) {
  summary["source"] = fs::absolute(spec.source).string();
  summary["epsilon_m"] = 0.0;  // not built here: no epsilon of its own
  if (spec.kind == SetKind::kFixed) {
    const trajset::TrajectorySet set = trajset::read_trajectory_set(spec.source);
    if (set.empty() || set.horizon() != val.futures.horizon()) {
      throw InputError(located(spec.source.string(), "holds " + std::to_string(set.size()) + " trajectories of " +
                                                         std::to_string(set.horizon()) + " points; the study needs " +
                                                         std::to_string(val.futures.horizon()) + " (sets.files '" +
                                                         spec.name + "')"));
    }
    trajset::write_trajectory_set_npy(run_dir() / spec.file(), set);
    summary["k"] = set.size();
    return trajset::nearest_elements(set, val.futures, trajset::Metric::kMax, false).distance_m;
  }
  // A dynamic or hybrid set file reads as one bin; a speed-conditioned one as its bins.
  const trajset::SpeedConditionedSet file_set = trajset::read_speed_conditioned_set(spec.source);
  const std::size_t k = file_set.max_size();
  if (k == 0 || file_set.horizon() != val.futures.horizon()) {
    throw InputError(located(spec.source.string(), "a set of " + std::to_string(k) + " elements of " +
                                                       std::to_string(file_set.horizon()) + " points; the study needs " +
                                                       std::to_string(val.futures.horizon()) + " (sets.files '" +
                                                       spec.name + "')"));
  }
  summary["epsilon_m"] = file_set.epsilon_m;
  summary["k"] = k;
  if (file_set.bins.size() == 1) {
    const trajset::DynamicSet& set = file_set.bins.front();
    trajset::write_dynamic_set(run_dir() / spec.file(), set);
    summary["kind"] = set.hybrid ? "hybrid" : "dynamic";
    summary["k_dynamic"] = set.profiles.size();
    summary["k_fixed"] = set.fixed.size();
    return trajset::nearest_in_dynamic_set(set, val.futures, val.speeds);
  }
  trajset::write_speed_conditioned_set(run_dir() / spec.file(), file_set);
  const trajset::StateCoverage c = trajset::coverage_of_speed_conditioned_set(
      file_set, val.futures, val.speeds, config_.sets.coverage_epsilons_m, trajset::Metric::kMax, false);
  summary["kind"] = "speed_conditioned";
  summary["bins"] = file_set.bins.size();
  // K (the model's classes) is the largest bin; an agent gets its own bin's elements.
  summary["elements_per_agent_mean"] = c.mean_elements;
  return c.nearest.distance_m;
}

void Experiment::stage_sets() {
  std::unique_ptr<Futures> train, val;  // read once, when a set needs building
  for (const SetSpec& spec : set_specs(config_.sets)) {
    const std::string kind(config::name(spec.kind));
    json hashed = {{"futures", futures_hash_},
                   {"kind", kind},
                   {"epsilon_m", spec.epsilon_m},
                   {"max_size", spec.max_size},
                   {"control_grid", spec.kind == SetKind::kFixed ? std::string() : config_.sets.control_grid},
                   {"coverage_epsilons_m", config_.sets.coverage_epsilons_m}};
    if (spec.speed_conditioned) hashed["speed"] = to_json(config_.sets.speed);
    // Joint hybrids drop redundant picks unless the config keeps them; a run made before
    // that (with hybrid_keep_redundant) resumes with its sets as they are.
    const bool joint_hybrid = spec.speed_conditioned ? config_.sets.speed.family == "hybrid"
                                                     : spec.kind == SetKind::kHybrid;
    if (joint_hybrid && !config_.sets.hybrid_keep_redundant) hashed["drop_redundant"] = true;
    if (!spec.source.empty()) {
      // A file's set: what it holds, not where it is (a changed file reruns the stage).
      hashed["control_grid"] = "";
      hashed["source_content"] = bytes_hash(io::read_file(spec.source));
    }
    const json inputs = versioned(hashed, "set");
    const auto& r = runner_.run("set/" + spec.name, inputs, "", [&](bool) {
      if (!train) {
        train = std::make_unique<Futures>(read_futures(run_dir(), "train"));
        val = std::make_unique<Futures>(read_futures(run_dir(), "val"));
      }
      json summary = {{"name", spec.name}, {"kind", kind}, {"file", spec.file()}};
      const std::vector<double> nearest = !spec.source.empty()          ? import_set(spec, *val, summary)
                                          : spec.speed_conditioned       ? build_speed_set(spec, *train, *val, summary)
                                          : spec.kind == SetKind::kFixed ? build_fixed_set(spec, *train, *val, summary)
                                                                         : build_dynamic_set(spec, *train, *val, summary);
      // The float32 rule of the cover itself (trajset::within), as `covernet trajset coverage`.
      const std::vector<double> covered = trajset::coverage_at(nearest, config_.sets.coverage_epsilons_m);
      json coverage = json::array();
      for (std::size_t i = 0; i < covered.size(); ++i) {
        coverage.push_back({{"epsilon_m", config_.sets.coverage_epsilons_m[i]}, {"covered", covered[i]}});
      }
      summary["val_coverage"] = coverage;
      summary["n_val"] = nearest.size();
      return StageOutcome{{spec.file()}, summary};
    });
    sets_[spec.name] = &r;
  }
}

void Experiment::stage_curve() {
  if (config_.sets.curve_epsilons_m.empty()) return;
  json hashed = {{"futures", futures_hash_},
                 {"epsilons_m", config_.sets.curve_epsilons_m},
                 {"control_grid", config_.sets.control_grid}};
  if (!config_.sets.hybrid_keep_redundant) hashed["drop_redundant"] = true;  // as the sets stage
  const json inputs = versioned(hashed, "curve");
  const auto& r = runner_.run("curve", inputs, "", [&](bool) {
    const Futures train = read_futures(run_dir(), "train");
    const auto profiles = control_profiles(config_.sets, train.futures.horizon(), config_.source);
    trajset::HybridSetOptions ho;
    ho.dynamic = dynamic_options(1.0, train.futures.horizon(), false);
    ho.drop_redundant = !config_.sets.hybrid_keep_redundant;
    const auto curve =
        trajset::hybrid_cover_curve(train.futures, train.speeds, profiles, config_.sets.curve_epsilons_m, ho);
    // "hybrid": the paper's order (profiles first); "joint": the joint greedy (the
    // default hybrid of the sets stage, before never_larger's choice).
    json fixed = json::array(), hybrid = json::array(), dyn = json::array(), hfix = json::array();
    json joint = json::array(), joint_dyn = json::array(), joint_fixed = json::array();
    for (const auto& p : curve) {
      fixed.push_back(p.fixed_size);
      hybrid.push_back(p.hybrid_size);
      dyn.push_back(p.hybrid_dynamic);
      hfix.push_back(p.hybrid_fixed);
      joint.push_back(p.joint_size);
      joint_dyn.push_back(p.joint_dynamic);
      joint_fixed.push_back(p.joint_fixed);
      runner_.log("curve: epsilon " + format_number(p.epsilon_m) + " m: fixed " + std::to_string(p.fixed_size) +
                  ", hybrid (profiles first) " + std::to_string(p.hybrid_size) + " (" +
                  std::to_string(p.hybrid_dynamic) + " dynamic), joint " + std::to_string(p.joint_size) + " (" +
                  std::to_string(p.joint_dynamic) + " dynamic)");
    }
    const json summary = {{"epsilon", config_.sets.curve_epsilons_m},
                          {"fixed", fixed},
                          {"hybrid", hybrid},
                          {"hybrid_dynamic", dyn},
                          {"hybrid_fixed", hfix},
                          {"joint", joint},
                          {"joint_dynamic", joint_dyn},
                          {"joint_fixed", joint_fixed},
                          {"n_candidates", train.futures.size()},
                          {"n_profiles_grid", profiles.size()}};
    maybe_fail(hooks_, "curve");
    io::write_text_atomic(run_dir() / "sets" / "curve.json", summary.dump(2) + "\n");
    return StageOutcome{{"sets/curve.json"}, summary};
  });
  curve_hash_ = r.hash;
}

std::size_t Experiment::modes_of(const ModelEntry& m) const {
  if (m.kind == PredictorKind::kMtp) return static_cast<std::size_t>(m.num_modes);
  if (m.kind == PredictorKind::kCoverNet || m.kind == PredictorKind::kMultiPath) {
    // CoverNet's physics element (model/physics_element.hpp) is one mode more.
    const bool physics = m.training.model.physics_element != config::PhysicsElement::kNone;
    return sets_.at(m.set)->outcome.summary.at("k").get<std::size_t>() + (physics ? 1 : 0);
  }
  return 1;
}

// The training config of a learned model: the entry's (typed and validated when the
// config loaded) with what only the run knows: the dataroot (a --dataroot override, the
// synthetic world's folder), the set's absolute path and, for MultiPath, the set's size.
config::TrainConfig Experiment::train_config(const ModelEntry& m, const Run& run) const {
  config::TrainConfig c = m.training;
  if (run) c.seed = *run;
  if (m.data) {
    // The entry's own world: its splits as read when the config loaded.
    c.dataroot = run_dir() / entry_world(m);
  } else {
    c.dataroot = data_.dataroot;
    c.version = data_.version;
    c.train_split = data_.train_split;
    c.select_split = data_.select_split;
    c.val_split = data_.val_split;
  }
  if (!m.init_from.empty()) {
    const ModelEntry& from = *config_.find_model(m.init_from);
    c.init.checkpoint = run_dir() / init_checkpoint_of(from.name, init_source_run(from, run, m.training.seed));
  }
  if (!m.set.empty()) {
    const StageResult* set = sets_.at(m.set);
    c.model.trajectory_set = run_dir() / set->outcome.summary.at("file").get<std::string>();
    if (m.kind == PredictorKind::kMultiPath) c.model.num_modes = set->outcome.summary.at("k").get<int>();
  }
  return c;
}

// A training config as stage hashes see it. Where a run trains does not change what it
// computes: a stage trained on one device is not redone on another. The speed options
// that do change the arithmetic count only when set, so that runs recorded before they
// existed keep their hashes.
json hashed_training(json training) {
  training.erase("device");
  training.erase("cudnn_benchmark");
  training.erase("memory_limit_gb");  // where it runs: the micro-batches follow the machine
  training.erase("fit_memory");
  if (training.value("mixed_precision", "none") == "none") training.erase("mixed_precision");
  if (training.value("accumulation_steps", 1) == 1) training.erase("accumulation_steps");
  if (!training.value("channels_last", false)) training.erase("channels_last");
  return training;
}

// Hashed without the absolute paths (a moved RUN_DIR still resumes): the set's and the
// data's stage hashes stand for them.
json Experiment::train_inputs(const ModelEntry& m, const Run& run) const {
  json hashed = hashed_training(config::to_json(train_config(m, run)));
  hashed["data"].erase("dataroot");
  hashed["model"].erase("trajectory_set");
  json inputs = {{"data", m.data ? entry_data_hash(m) : data_hash_},
                 {"set", m.set.empty() ? std::string() : sets_.at(m.set)->hash},
                 {"train", hashed}};
  if (!m.init_from.empty()) {
    hashed["init"].erase("checkpoint");  // an absolute path: init_inputs stands for it
    inputs["train"] = hashed;
    inputs["init_from"] = init_inputs(m, run);
  }
  return versioned(inputs, "train");
}

// What a fine-tune starts from: the other entry's training (its stage's inputs) and the
// checkpoint it wrote (the CRC-32 and size its header records: train::checkpoint_fingerprint),
// so that the fine-tune reruns when that checkpoint changes, also when it was
// retrained under the same inputs. "" while the checkpoint is not there yet.
json Experiment::init_inputs(const ModelEntry& m, const Run& run) const {
  const ModelEntry& from = *config_.find_model(m.init_from);
  const Run from_run = init_source_run(from, run, m.training.seed);
  const std::string header = train::checkpoint_fingerprint(run_dir() / init_checkpoint_of(from.name, from_run));
  const std::string fingerprint = header.empty() ? "" : bytes_hash(header);
  return {{"model", from.name}, {"train", json_hash(train_inputs(from, from_run))}, {"checkpoint", fingerprint}};
}

json Experiment::eval_inputs(const ModelEntry& m, const Run& run) const {
  json model = to_json(m);
  if (model.contains("training")) model["training"] = hashed_training(model["training"]);
  model.erase("seeds");  // a run's evaluation depends on its own seed (below), not the others'
  json inputs = {{"data", data_hash_}, {"model", model}, {"evaluation", to_json(config_.evaluation)}};
  if (m.learned()) inputs["train"] = json_hash(train_inputs(m, run));
  if (run) inputs["seed"] = *run;
  return versioned(inputs, "eval");
}

json Experiment::model_eval_inputs(const ModelEntry& m) const {
  if (!per_seed(m)) return eval_inputs(m, std::nullopt);
  json runs = json::array();
  for (const Run& run : runs_of(m)) runs.push_back(json_hash(eval_inputs(m, run)));
  return versioned({{"runs", runs}, {"seeds", m.seeds}, {"label", m.display_name()}}, "eval");
}

// Every run of `m`, after the entry it fine-tunes from (init_from; trained here too when
// not selected: its checkpoint is this one's input) and its own world (entry data).
void Experiment::train_model(const ModelEntry& m, std::set<std::string>& trained) {
  if (!trained.insert(m.name).second) return;
  if (!m.init_from.empty()) {
    const ModelEntry& from = *config_.find_model(m.init_from);
    if (!trained.count(from.name) && !options_.only.empty() &&
        std::find(selected_.begin(), selected_.end(), &from) == selected_.end()) {
      runner_.log("train/" + m.name + ": starts from '" + from.name + "' (init_from): training it first");
    }
    train_model(from, trained);
  }
  stage_entry_data(m);
  for (const Run& run : runs_of(m)) stage_train(m, run);
}

void Experiment::stage_train(const ModelEntry& m, const Run& run) {
  const std::string stage = "train/" + m.name + run_suffix(run);
  const config::TrainConfig tc = train_config(m, run);
  const json inputs = train_inputs(m, run);
  const std::string dir = "models/" + m.name + run_suffix(run);
  const std::string work = dir + "/train";
  runner_.run(stage, inputs, work, [&](bool resume) {
    if (const std::string problem = tc.validate(); !problem.empty()) {
      throw InputError(located(config_.source, "model '" + m.name + "': " + problem));
    }
    if (!runner_.follower()) {
      io::write_text_atomic(run_dir() / dir / "train_config.json", config::to_json(tc).dump(2) + "\n");
    }
    maybe_fail(hooks_, stage);
    const TrainOutcome t = train_learned_model(tc, run_dir() / work, resume, options_.show_progress, options_.distributed);
    const fs::path best = fs::relative(fs::absolute(t.best_checkpoint), run_dir());
    return StageOutcome{{best.string(), dir + "/train_config.json"},
                        {{"checkpoint", best.string()},
                         {"epochs_done", t.epochs_done},
                         {"best_val_min_ade_5", t.best_val_min_ade_5},
                         {"machine", machine_record()}}};
  }, /*collective=*/true);
}

// With evaluation.on_road_first a learned model returns all of its modes, so that the
// drivable area chooses among the whole set, not only among the network's top_modes.
std::unique_ptr<predict::Predictor> Experiment::predictor_of(const ModelEntry& m, const Run& run) {
  if (!m.learned()) return predict::make_physics_predictor(std::string(config::name(m.kind)));
  const auto& t = runner_.results().at("train/" + m.name + run_suffix(run));
  const int top = eval::modes_before_on_road_ranking(config_.evaluation.on_road_first, config_.evaluation.top_modes);
  return load_learned_predictor(run_dir() / t.outcome.summary.at("checkpoint").get<std::string>(), tables(), top,
                                m.training.device);
}

void Experiment::stage_eval(const ModelEntry& m, const Run& run) {
  const std::string stage = "eval/" + m.name + run_suffix(run);
  const EvaluationConfig& ev = config_.evaluation;
  const json inputs = eval_inputs(m, run);
  const std::string dir = "models/" + m.name + run_suffix(run);
  runner_.run(stage, inputs, "", [&](bool) {
    fs::create_directories(run_dir() / dir);
    eval::DrivableAreaCache areas(data_.dataroot, "set evaluation.off_road to false");
    std::unique_ptr<predict::Predictor> predictor = predictor_of(m, run);
    predictor = eval::with_on_road_ranking(std::move(predictor), ev.on_road_first, ev.top_modes, areas.lookup());
    const auto tokens =
        even_spread(ns::load_prediction_split(data_.dataroot, data_.val_split, config_.data.splits).tokens,
                    ev.max_samples);
    // The agents with a full 6 s ground truth (the challenge's splits have only those).
    const ns::SplitSamples agents = ns::samples_with_full_future(helper(), tokens, 12);
    const std::size_t skipped = agents.short_future;
    if (agents.samples.empty()) {
      throw InputError(data_.dataroot.string() + ": split " + data_.val_split + " has no agent to evaluate");
    }
    eval::ScoreOptions so;
    so.predict.top_modes = static_cast<std::size_t>(ev.top_modes);
    so.predict.label = "predict " + m.name;
    so.predict.show_progress = options_.show_progress;
    so.predict.after_batch = [&](std::size_t done) {
      if (done <= so.predict.batch_size) maybe_fail(hooks_, stage);  // after the first batch
    };
    so.evaluation.paper_hit_distance_m = ev.hit_distance_m;
    so.hit_k_max = static_cast<std::size_t>(ev.hit_k_max);
    so.where = stage;
    const eval::PredictorScore score =
        eval::score_predictor(*predictor, agents.samples, so, ev.off_road ? areas.lookup() : nullptr);
    predict::write_submission(run_dir() / dir / "predictions.json", score.predictions);
    const eval::MetricsReport& report = score.report;
    eval::write_metrics(run_dir() / dir / "METRICS.json", report);
    const eval::EvaluationOptions& eo = so.evaluation;
    const std::vector<double>& hits = score.hit_rate_by_k;
    const std::string d = format_number(ev.hit_distance_m);
    const std::size_t k5 = std::find(eo.k_to_report.begin(), eo.k_to_report.end(), 5) - eo.k_to_report.begin();
    json row = {{"model", m.name},
                {"label", m.display_name()},
                {"kind", std::string(config::name(m.kind))},
                {"modes", modes_of(m)},
                {"n", report.n},
                {"minADE_1", report.paper_min_ade_k.at(0)},
                {"minADE_5", report.paper_min_ade_k.at(1)},
                {"minADE_10", report.paper_min_ade_k.at(2)},
                {"minADE_15", report.paper_min_ade_k.at(3)},
                {"FDE", report.paper_fde_1},
                {"HitRate_5_" + d + "m", report.paper_hit_rate},
                {"MissRate_5_2m", report.miss_rate_k.at(k5)},
                {"OffRoadRate", report.off_road_rate ? json(*report.off_road_rate) : json(nullptr)},
                {"hit_rate_by_k", hits},
                {"predictions", dir + "/predictions.json"},
                {"skipped_short", skipped}};
    if (run) row["seed"] = *run;
    const json agents_json = per_agent_metrics(score, agents.samples, so, ev.off_road ? areas.lookup() : nullptr, d);
    row["ci95"] = intervals_of(agents_json, metric_keys(ev.hit_distance_m));
    io::write_text_atomic(run_dir() / dir / "per_agent.json", agents_json.dump() + "\n");
    io::write_text_atomic(run_dir() / dir / "row.json", row.dump(2) + "\n");
    return StageOutcome{{dir + "/predictions.json", dir + "/METRICS.json", dir + "/row.json", dir + "/per_agent.json"},
                        {{"row", row}}};
  });
}

// The model's row over its seeds: each metric's mean over the runs, its sample standard
// deviation ("std") and a bootstrap interval over agents of the per-agent values averaged
// over the runs ("ci95"); every run's row under "runs" (results.json keeps them all).
void Experiment::stage_seeds_summary(const ModelEntry& m) {
  const std::string stage = "eval/" + m.name;
  const std::string dir = "models/" + m.name;
  runner_.run(stage, model_eval_inputs(m), "", [&](bool) {
    std::vector<json> rows, agents;
    for (const Run& run : runs_of(m)) {
      rows.push_back(runner_.results().at(stage + run_suffix(run)).outcome.summary.at("row"));
      agents.push_back(json::parse(io::read_file(run_dir() / dir / ("seed" + std::to_string(*run)) / "per_agent.json")));
    }
    const std::vector<std::string> keys = metric_keys(config_.evaluation.hit_distance_m);
    json row = seeds_row(rows, keys);
    row["ci95"] = intervals_of(mean_per_agent(agents, keys, stage), keys);
    fs::create_directories(run_dir() / dir);
    io::write_text_atomic(run_dir() / dir / "row.json", row.dump(2) + "\n");
    return StageOutcome{{dir + "/row.json"}, {{"row", row}}};
  });
}

void Experiment::stage_report() {
  ReportInput in;
  in.config = &config_;
  in.run_dir = run_dir();
  in.show_progress = options_.show_progress;
  json evals = json::object();
  for (const ModelEntry& m : config_.models) {
    const StageResult* r = nullptr;
    if (auto it = runner_.results().find("eval/" + m.name); it != runner_.results().end()) r = &it->second;
    if (auto it = previous_evals_.find(m.name); it != previous_evals_.end()) r = &it->second;
    if (r) {
      in.rows.push_back(r->outcome.summary.at("row"));
      evals[m.name] = r->hash;
    } else {
      in.pending.push_back({m.name, "not run (not selected this time, or not evaluated yet)"});
    }
  }
  for (const auto& [stage, r] : runner_.results()) {
    if (stage.rfind("train/", 0) == 0 && r.outcome.summary.contains("machine")) {
      in.trained_on[stage] = r.outcome.summary.at("machine");
    }
  }
  for (const SetSpec& spec : set_specs(config_.sets)) in.sets.push_back(sets_.at(spec.name)->outcome.summary);
  if (!curve_hash_.empty()) in.curve = runner_.results().at("curve").outcome.summary;
  in.data = {{"data", runner_.results().at("data").outcome.summary},
             {"futures", runner_.results().at("futures").outcome.summary}};
  json set_hashes = json::object();
  for (const auto& [name, r] : sets_) set_hashes[name] = r->hash;
  const json inputs = {{"evals", evals},
                       {"sets", set_hashes},
                       {"curve", curve_hash_},
                       {"name", config_.name},
                       {"labels", [&] {
                          json l = json::object();
                          for (const ModelEntry& m : config_.models) l[m.name] = m.display_name();
                          return l;
                        }()},
                       {"examples", config_.evaluation.examples},
                       {"example_models", config_.evaluation.example_models},
                       {"picture_speeds_mps", config_.sets.picture_speeds_mps},
                       {"report_version", 2}};
  runner_.run("report", versioned(inputs, "report"), "figures", [&](bool) {
    if (config_.evaluation.examples > 0 && !in.rows.empty()) in.helper = &helper();
    maybe_fail(hooks_, "report");
    return StageOutcome{write_report(in), {{"rows", in.rows.size()}, {"pending", in.pending.size()}}};
  });
}

ExperimentResult Experiment::run() {
  const auto start = std::chrono::steady_clock::now();
  if (rank_ > 0) {
    // c10d: rank 0 runs and records every stage in the shared RUN_DIR; the other ranks
    // wait for its records and join it in training.
    runner_.set_follower(options_.follower_wait_s);
  }
  select_models();
  runner_.log("config " + config_.source + " -> " + run_dir().string() + " (" + std::to_string(selected_.size()) +
              " of " + std::to_string(config_.models.size()) + " models" +
              (rank_ > 0 ? ", c10d rank " + std::to_string(rank_) + ": training only" : "") + ")");
  if (rank_ == 0) io::write_text_atomic(run_dir() / "config.json", to_json(config_).dump(2) + "\n");
  stage_data();
  stage_futures();
  stage_sets();
  stage_curve();
  std::set<std::string> trained;
  for (const ModelEntry* m : selected_) {
    if (m->learned()) train_model(*m, trained);
  }
  ExperimentResult result;
  json stages = json::object();
  if (rank_ == 0) {
    for (const ModelEntry* m : selected_) {
      for (const Run& run : runs_of(*m)) stage_eval(*m, run);
      if (per_seed(*m)) stage_seeds_summary(*m);
    }
    // Models not selected this time but evaluated before under the same inputs count too.
    for (const ModelEntry& m : config_.models) {
      if (std::find(selected_.begin(), selected_.end(), &m) != selected_.end()) continue;
      if (auto done = runner_.complete("eval/" + m.name, json_hash(model_eval_inputs(m)))) {
        previous_evals_[m.name] = std::move(*done);
      }
    }
    stage_report();
    result.report_md = run_dir() / "results.md";
    result.report_json = run_dir() / "results.json";
    result.index_html = run_dir() / "index.html";
  }
  std::size_t ran = 0, skipped = 0;
  for (const auto& [name, r] : runner_.results()) {
    stages[name] = r.ran ? "ran" : "skipped";
    (r.ran ? ran : skipped) += 1;
  }
  json rows = json::array();
  if (rank_ == 0) {
    for (const ModelEntry& m : config_.models) {  // config order, as the table
      const auto it = runner_.results().find("eval/" + m.name);
      if (it == runner_.results().end()) continue;
      json row = it->second.outcome.summary.at("row");
      row.erase("hit_rate_by_k");
      rows.push_back(row);
    }
  }
  result.summary = {{"command", "experiment"},
                    {"config", config_.source},
                    {"run_dir", run_dir().string()},
                    {"stages", stages},
                    {"ran", ran},
                    {"skipped", skipped},
                    {"rows", rows},
                    {"training_built", learned_models_available()},
                    {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  if (rank_ == 0) {
    result.summary["report"] = result.index_html.string();
    result.summary["results_md"] = result.report_md.string();
  }
  return result;
}

}  // namespace

ExperimentResult run_experiment(const ExperimentConfig& config, const ExperimentOptions& options,
                                const ExperimentTestHooks& hooks) {
  if (const std::string p = options.validate(); !p.empty()) throw InputError("ExperimentOptions." + p);
  Experiment e(config, options, hooks);
  return e.run();
}

}  // namespace covernet::experiment
