#include "covernet/experiment/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/core/even_spread.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/data/nuscenes/futures.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/eval/evaluate.hpp"
#include "covernet/eval/metrics.hpp"
#include "covernet/eval/polygon_drivable_area.hpp"
#include "covernet/experiment/learned.hpp"
#include "covernet/experiment/report.hpp"
#include "covernet/experiment/stage.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/predict/physics.hpp"
#include "covernet/predict/submission.hpp"
#include "covernet/synth/dataroot.hpp"
#include "covernet/trajset/control_profiles.hpp"
#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/hybrid_set.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"

namespace covernet::experiment {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using nlohmann::json;

std::string ExperimentOptions::validate() const {
  if (run_dir.empty()) return "run_dir: must be given";
  return "";
}

bool built_with_training() { return learned_models_available(); }

namespace {

// Where the data of the study live once the data stage has run.
struct DataInfo {
  fs::path dataroot;  // absolute
  std::string version, train_split, val_split;
};

void maybe_fail(const ExperimentOptions& options, const std::string& stage) {
  if (options.fail_in_stage == stage) {
    throw std::runtime_error("experiment: stage " + stage + " interrupted (test hook fail_in_stage)");
  }
}

class Experiment {
 public:
  Experiment(const ExperimentConfig& config, const ExperimentOptions& options)
      : config_(config), options_(options), runner_(fs::absolute(options.run_dir), options.show_progress) {}

  ExperimentResult run();

 private:
  const fs::path& run_dir() const { return runner_.run_dir(); }
  void select_models();
  void stage_data();
  void stage_futures();
  void stage_sets();
  void stage_curve();
  void stage_train(const ModelEntry& m);
  void stage_eval(const ModelEntry& m);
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
  json train_json(const ModelEntry& m) const;
  json train_inputs(const ModelEntry& m) const;
  json eval_inputs(const ModelEntry& m) const;
  std::size_t modes_of(const ModelEntry& m) const;

  const ExperimentConfig& config_;
  const ExperimentOptions& options_;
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
      throw InputError("--only: '" + n + "' is not a model of " + config_.source + " (" + list + ")");
    }
  }
  for (const ModelEntry& m : config_.models) {
    if (wanted.empty() || wanted.count(m.name)) selected_.push_back(&m);
  }
  // Fail before any work when the build cannot run a selected model.
  for (const ModelEntry* m : selected_) {
    if (m->learned() && !learned_models_available()) {
      throw InputError(located(config_.source, "model '" + m->name + "' (kind " + m->kind +
                                                   "): this build of covernet has no libtorch (covernet_train "
                                                   "was not built), so learned models cannot run; rebuild with "
                                                   "libtorch-dev installed, or pass --only with the physics "
                                                   "baselines"));
    }
  }
}

void Experiment::stage_data() {
  const DataConfig& d = config_.data;
  data_.version = d.version;
  data_.train_split = d.train_split;
  data_.val_split = d.val_split;
  json inputs = to_json(d);
  if (d.source == "synth") {
    data_.dataroot = run_dir() / "data" / "world";
    const auto& r = runner_.run("data", inputs, "data/world", [&](bool) {
      synth::SynthOptions s;
      s.out = data_.dataroot;
      s.version = d.version;
      s.scenes = d.scenes;
      s.seed = d.seed;
      s.val_fraction = d.val_fraction;
      s.show_progress = options_.show_progress;
      s.overview_png = run_dir() / "data" / "world_scene0.png";
      if (const std::string p = s.validate(); !p.empty()) throw InputError(located(config_.source, "data: " + p));
      const synth::SynthSummary sum = synth::generate_dataroot(s);
      maybe_fail(options_, "data");
      return StageOutcome{{"data/world/" + d.version + "/sample_annotation.json",
                           "data/world/maps/prediction/splits.json", "data/world_scene0.png"},
                          {{"dataroot", "data/world"},
                           {"scenes", sum.scenes},
                           {"train_scenes", sum.train_scenes},
                           {"val_scenes", sum.val_scenes},
                           {"train_samples", sum.train_samples},
                           {"val_samples", sum.val_samples},
                           {"annotations", sum.annotations}}};
    });
    data_hash_ = r.hash;
  } else {
    fs::path root = options_.dataroot_override.empty() ? d.dataroot : options_.dataroot_override;
    if (root.empty()) {
      throw InputError(located(config_.source, "data.dataroot: not given (put it in the config or pass --dataroot)"));
    }
    if (!fs::is_directory(root / d.version)) {
      throw InputError(located(config_.source, "data: dataroot " + root.string() + " has no table folder " +
                                                   d.version + "/ (data.version)"));
    }
    data_.dataroot = fs::absolute(root);
    inputs["dataroot"] = data_.dataroot.string();
    const auto& r = runner_.run("data", inputs, "", [&](bool) {
      const auto train = ns::load_prediction_split(data_.dataroot, d.train_split);
      const auto val = ns::load_prediction_split(data_.dataroot, d.val_split);
      maybe_fail(options_, "data");
      return StageOutcome{{},
                          {{"dataroot", data_.dataroot.string()},
                           {"train_samples", train.tokens.size()},
                           {"val_samples", val.tokens.size()},
                           {"train_scenes", train.scenes.size()},
                           {"val_scenes", val.scenes.size()}}};
    });
    data_hash_ = r.hash;
  }
}

void Experiment::stage_futures() {
  const json inputs = {{"data", data_hash_}, {"horizon", 12}, {"future_s", 6.0}};
  const auto& r = runner_.run("futures", inputs, "", [&](bool) {
    fs::create_directories(run_dir() / "sets");
    json summary = json::object();
    for (const auto& [split, prefix] : {std::pair{data_.train_split, std::string("train")},
                                        std::pair{data_.val_split, std::string("val")}}) {
      const auto tokens = ns::load_prediction_split(data_.dataroot, split).tokens;
      ns::FutureSetOptions fo;
      fo.show_progress = options_.show_progress;
      const ns::SplitFutures f = ns::collect_futures(helper(), tokens, fo);
      if (f.tokens.empty()) {
        throw InputError(data_.dataroot.string() + ": split " + split + " has no agent with a 6 s future");
      }
      io::write_npy(run_dir() / "sets" / (prefix + "_futures.npy"), {f.tokens.size(), f.horizon, 2}, f.futures);
      io::write_npy(run_dir() / "sets" / (prefix + "_states.npy"), {f.tokens.size(), 3}, f.states);
      summary[prefix] = {{"split", split}, {"n", f.tokens.size()}, {"skipped_short", f.skipped_short}};
      maybe_fail(options_, "futures");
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

void Experiment::stage_sets() {
  const std::vector<SetSpec> specs = set_specs(config_.sets);
  std::unique_ptr<Futures> train, val;  // read once, when a set needs building
  auto load = [&] {
    if (!train) {
      train = std::make_unique<Futures>(read_futures(run_dir(), "train"));
      val = std::make_unique<Futures>(read_futures(run_dir(), "val"));
    }
  };
  for (const SetSpec& spec : specs) {
    const json inputs = {{"futures", futures_hash_},
                         {"kind", spec.kind},
                         {"epsilon_m", spec.epsilon_m},
                         {"max_size", spec.max_size},
                         {"control_grid", spec.kind == "fixed" ? std::string() : config_.sets.control_grid},
                         {"coverage_epsilons_m", config_.sets.coverage_epsilons_m}};
    const auto& r = runner_.run("set/" + spec.name, inputs, "", [&](bool) {
      load();
      const bool progress = options_.show_progress;
      const std::size_t horizon = train->futures.horizon();
      json summary = {{"name", spec.name}, {"kind", spec.kind}, {"file", spec.file()}};
      std::vector<double> nearest;  // per val future, max point-wise distance to the set
      if (spec.kind == "fixed") {
        trajset::FixedCoverOptions fo;
        fo.show_progress = false;
        auto cover = [&](double eps) {
          fo.epsilon_m = eps;
          return trajset::greedy_cover(train->futures, fo).chosen;
        };
        std::vector<std::size_t> chosen;
        double eps = spec.epsilon_m;
        if (spec.max_size > 0) {
          // The smallest epsilon (to 1%) whose cover has at most max_size elements.
          double lo = 0.0, hi = 1.0;
          std::vector<std::size_t> best = cover(hi);
          while (best.size() > static_cast<std::size_t>(spec.max_size) && hi < 200.0) {
            lo = hi;
            hi *= 2.0;
            best = cover(hi);
          }
          while (hi - lo > 0.01 * hi) {
            const double mid = 0.5 * (lo + hi);
            auto c = cover(mid);
            if (c.size() <= static_cast<std::size_t>(spec.max_size)) {
              hi = mid;
              best = std::move(c);
            } else {
              lo = mid;
            }
          }
          chosen = std::move(best);
          eps = hi;
        } else {
          fo.show_progress = progress;
          chosen = cover(eps);
        }
        const trajset::TrajectorySet set = train->futures.subset(chosen);
        maybe_fail(options_, "set/" + spec.name);
        trajset::write_trajectory_set_npy(run_dir() / spec.file(), set);
        summary["epsilon_m"] = eps;
        summary["k"] = set.size();
        nearest = trajset::nearest_elements(set, val->futures, trajset::Metric::kMax, false).distance_m;
      } else {
        const auto profiles = control_profiles(config_.sets, horizon, config_.source);
        trajset::DynamicSet set;
        if (spec.kind == "dynamic") {
          auto o = dynamic_options(spec.epsilon_m, horizon, progress);
          if (spec.max_size > 0) o.max_profiles = static_cast<std::size_t>(spec.max_size);
          const auto cover = trajset::prune_profiles(train->futures, train->speeds, profiles, o);
          set = trajset::make_dynamic_set(profiles, cover, o);
          summary["train_coverage"] = static_cast<double>(cover.n_covered) / static_cast<double>(cover.n_candidates);
        } else {
          trajset::HybridSetOptions ho;
          ho.dynamic = dynamic_options(spec.epsilon_m, horizon, progress);
          const auto result = trajset::build_hybrid_set(train->futures, train->speeds, profiles, ho);
          set = result.set;
          summary["train_coverage"] = 1.0;
        }
        maybe_fail(options_, "set/" + spec.name);
        trajset::write_dynamic_set(run_dir() / spec.file(), set);
        summary["epsilon_m"] = spec.epsilon_m;
        summary["k"] = set.size();
        summary["k_dynamic"] = set.profiles.size();
        summary["k_fixed"] = set.fixed.size();
        nearest = trajset::nearest_in_dynamic_set(set, val->futures, val->speeds);
      }
      json coverage = json::array();
      for (double e : config_.sets.coverage_epsilons_m) {
        std::size_t covered = 0;
        for (double d : nearest) covered += d <= e ? 1 : 0;
        coverage.push_back({{"epsilon_m", e},
                            {"covered", nearest.empty() ? 0.0 : static_cast<double>(covered) /
                                                                    static_cast<double>(nearest.size())}});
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
  const json inputs = {{"futures", futures_hash_},
                       {"epsilons_m", config_.sets.curve_epsilons_m},
                       {"control_grid", config_.sets.control_grid}};
  const auto& r = runner_.run("curve", inputs, "", [&](bool) {
    const Futures train = read_futures(run_dir(), "train");
    const auto profiles = control_profiles(config_.sets, train.futures.horizon(), config_.source);
    trajset::HybridSetOptions ho;
    ho.dynamic = dynamic_options(1.0, train.futures.horizon(), false);
    const auto curve =
        trajset::hybrid_cover_curve(train.futures, train.speeds, profiles, config_.sets.curve_epsilons_m, ho);
    json fixed = json::array(), hybrid = json::array(), dyn = json::array(), hfix = json::array();
    for (const auto& p : curve) {
      fixed.push_back(p.fixed_size);
      hybrid.push_back(p.hybrid_size);
      dyn.push_back(p.hybrid_dynamic);
      hfix.push_back(p.hybrid_fixed);
      runner_.log("curve: epsilon " + format_number(p.epsilon_m) + " m: fixed " + std::to_string(p.fixed_size) +
                  ", hybrid " + std::to_string(p.hybrid_size) + " (" + std::to_string(p.hybrid_dynamic) +
                  " dynamic)");
    }
    const json summary = {{"epsilon", config_.sets.curve_epsilons_m}, {"fixed", fixed},
                          {"hybrid", hybrid},                         {"hybrid_dynamic", dyn},
                          {"hybrid_fixed", hfix},                     {"n_candidates", train.futures.size()},
                          {"n_profiles_grid", profiles.size()}};
    maybe_fail(options_, "curve");
    io::write_text_atomic(run_dir() / "sets" / "curve.json", summary.dump(2) + "\n");
    return StageOutcome{{"sets/curve.json"}, summary};
  });
  curve_hash_ = r.hash;
}

std::size_t Experiment::modes_of(const ModelEntry& m) const {
  if (m.kind == "mtp") return static_cast<std::size_t>(m.num_modes);
  if (m.kind == "covernet" || m.kind == "multipath") {
    return sets_.at(m.set)->outcome.summary.at("k").get<std::size_t>();
  }
  return 1;
}

// The train::TrainConfig JSON of a learned model (train/config.cpp's schema): the
// training defaults, the entry's overrides, the data of the study and the model's kind,
// set and modes; the model's input size follows the raster unless given.
json Experiment::train_json(const ModelEntry& m) const {
  json j = config_.training;
  j.merge_patch(m.training);
  json model = j.value("model", json::object());
  model.merge_patch(m.model);
  model["kind"] = m.kind;
  if (m.kind == "mtp") model["num_modes"] = m.num_modes;
  if (!m.set.empty()) {
    const StageResult* set = sets_.at(m.set);
    model["trajectory_set"] = (run_dir() / set->outcome.summary.at("file").get<std::string>()).string();
    if (m.kind == "multipath") {
      model["num_modes"] = set->outcome.summary.at("k");
      model["dynamic_anchors"] = set->outcome.summary.at("kind") != "fixed";
    }
  }
  // raster::RasterParams::rows()/cols(): Python int() of extent / resolution.
  const json raster = j.value("raster", json::object());
  auto number = [&](const char* key, double fallback) {
    return raster.contains(key) && raster.at(key).is_number() ? raster.at(key).get<double>() : fallback;
  };
  const double res = number("resolution_m", 0.1);
  if (res > 0.0) {
    if (!model.contains("input_rows")) {
      model["input_rows"] = static_cast<int>(std::trunc((number("meters_ahead", 40.0) + number("meters_behind", 10.0)) / res));
    }
    if (!model.contains("input_cols")) {
      model["input_cols"] = static_cast<int>(std::trunc((number("meters_left", 25.0) + number("meters_right", 25.0)) / res));
    }
  }
  j["model"] = model;
  json data = j.value("data", json::object());
  data["dataroot"] = data_.dataroot.string();
  data["version"] = data_.version;
  data["train_split"] = data_.train_split;
  data["val_split"] = data_.val_split;
  j["data"] = data;
  return j;
}

// Hashed without the absolute paths (a moved RUN_DIR still resumes): the set's and the
// data's stage hashes stand for them.
json Experiment::train_inputs(const ModelEntry& m) const {
  json hashed = train_json(m);
  hashed["data"].erase("dataroot");
  hashed["model"].erase("trajectory_set");
  return {{"data", data_hash_}, {"set", m.set.empty() ? std::string() : sets_.at(m.set)->hash}, {"train", hashed}};
}

json Experiment::eval_inputs(const ModelEntry& m) const {
  json inputs = {{"data", data_hash_}, {"model", to_json(m)}, {"evaluation", to_json(config_.evaluation)}};
  if (m.learned()) inputs["train"] = json_hash(train_inputs(m));
  return inputs;
}

void Experiment::stage_train(const ModelEntry& m) {
  const std::string stage = "train/" + m.name;
  const json tj = train_json(m);
  const json inputs = train_inputs(m);
  const std::string work = "models/" + m.name + "/train";
  const auto& r = runner_.run(stage, inputs, work, [&](bool resume) {
    const std::string where = config_.source + ": model '" + m.name + "'";
    check_train_config(tj, where);
    if (!runner_.follower()) {
      io::write_text_atomic(run_dir() / "models" / m.name / "train_config.json", tj.dump(2) + "\n");
    }
    maybe_fail(options_, stage);
    const TrainOutcome t = train_learned_model(tj, where, run_dir() / work, resume);
    const fs::path best = fs::relative(fs::absolute(t.best_checkpoint), run_dir());
    return StageOutcome{{best.string(), "models/" + m.name + "/train_config.json"},
                        {{"checkpoint", best.string()},
                         {"epochs_done", t.epochs_done},
                         {"best_val_min_ade_5", t.best_val_min_ade_5}}};
  }, /*collective=*/true);
  (void)r;
}

void Experiment::stage_eval(const ModelEntry& m) {
  const std::string stage = "eval/" + m.name;
  const EvaluationConfig& ev = config_.evaluation;
  const json inputs = eval_inputs(m);
  const std::string dir = "models/" + m.name;
  runner_.run(stage, inputs, "", [&](bool) {
    fs::create_directories(run_dir() / dir);
    std::unique_ptr<predict::Predictor> predictor;
    if (m.learned()) {
      const auto& t = runner_.results().at("train/" + m.name);
      predictor = load_learned_predictor(run_dir() / t.outcome.summary.at("checkpoint").get<std::string>(),
                                         tables(), ev.top_modes);
    } else {
      predictor = predict::make_physics_predictor(m.kind);
    }
    const auto tokens =
        even_spread(ns::load_prediction_split(data_.dataroot, data_.val_split).tokens, ev.max_samples);
    // The agents with a full 6 s ground truth (the challenge's splits have only those).
    std::vector<data::AgentSample> samples;
    eval::GroundTruthByToken truth;
    std::size_t skipped = 0;
    for (const std::string& token : tokens) {
      data::AgentSample s = helper().agent_sample(token);
      if (s.future_global.size() < 12) {
        ++skipped;
        continue;
      }
      truth[token] = {predict::Trajectory(s.future_global.begin(), s.future_global.begin() + 12), s.map_name};
      samples.push_back(std::move(s));
    }
    if (samples.empty()) throw InputError(data_.dataroot.string() + ": split " + data_.val_split + " has no agent to evaluate");
    std::vector<predict::Prediction> predictions;
    predictions.reserve(samples.size());
    {
      Progress progress("predict " + m.name, samples.size(), options_.show_progress);
      constexpr std::size_t kBatch = 32;
      for (std::size_t i = 0; i < samples.size(); i += kBatch) {
        const std::size_t n = std::min(kBatch, samples.size() - i);
        for (auto& p : predictor->predict_batch(std::span(samples).subspan(i, n))) {
          predictions.push_back(predict::keep_most_probable(p, static_cast<std::size_t>(ev.top_modes)));
        }
        progress.update(i + n);
        if (i == 0) maybe_fail(options_, stage);
      }
    }
    predict::write_submission(run_dir() / dir / "predictions.json", predictions);
    std::map<std::string, std::unique_ptr<eval::PolygonDrivableArea>> areas;
    eval::DrivableAreaLookup lookup;
    if (ev.off_road) {
      lookup = [&](const std::string& map) -> const eval::DrivableArea* {
        auto& slot = areas[map];
        if (!slot) slot = eval::load_polygon_drivable_area(data_.dataroot, map, "set evaluation.off_road to false");
        return slot.get();
      };
    }
    eval::EvaluationOptions eo;
    eo.paper_hit_distance_m = ev.hit_distance_m;
    const eval::MetricsReport report = eval::evaluate(predictions, truth, eo, lookup, stage);
    eval::write_metrics(run_dir() / dir / "METRICS.json", report);
    // Fig. 6: HitRate_{k, d} for k = 1 .. hit_k_max.
    std::vector<double> hits(static_cast<std::size_t>(ev.hit_k_max), 0.0);
    for (const auto& p : predictions) {
      const auto& gt = truth.at(p.token()).future_global;
      for (int k = 1; k <= ev.hit_k_max; ++k) {
        hits[static_cast<std::size_t>(k - 1)] += eval::hit_top_k(p, gt, static_cast<std::size_t>(k), ev.hit_distance_m);
      }
    }
    for (double& h : hits) h /= static_cast<double>(predictions.size());
    const std::string d = format_number(ev.hit_distance_m);
    const std::size_t k5 = std::find(eo.k_to_report.begin(), eo.k_to_report.end(), 5) - eo.k_to_report.begin();
    json row = {{"model", m.name},
                {"label", m.display_name()},
                {"kind", m.kind},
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
    io::write_text_atomic(run_dir() / dir / "row.json", row.dump(2) + "\n");
    return StageOutcome{{dir + "/predictions.json", dir + "/METRICS.json", dir + "/row.json"}, {{"row", row}}};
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
      in.pending.push_back({m.name, "not run (not selected by --only, or not evaluated yet)"});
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
  runner_.run("report", inputs, "figures", [&](bool) {
    if (config_.evaluation.examples > 0 && !in.rows.empty()) in.helper = &helper();
    maybe_fail(options_, "report");
    return StageOutcome{write_report(in), {{"rows", in.rows.size()}, {"pending", in.pending.size()}}};
  });
}

ExperimentResult Experiment::run() {
  const auto start = std::chrono::steady_clock::now();
  if (const char* rank = std::getenv("RANK")) rank_ = std::atoi(rank);
  if (rank_ > 0) {
    // c10d: rank 0 runs and records every stage in the shared RUN_DIR; the other ranks
    // wait for its records and join it in training.
    double wait_s = 6 * 3600.0;
    if (const char* w = std::getenv("COVERNET_EXPERIMENT_WAIT_S")) wait_s = std::atof(w);
    runner_.set_follower(wait_s);
  }
  select_models();
  runner_.log("config " + config_.source + " -> " + run_dir().string() + " (" + std::to_string(selected_.size()) +
              " of " + std::to_string(config_.models.size()) + " models" +
              (rank_ > 0 ? ", c10d rank " + std::to_string(rank_) + ": training only" : "") + ")");
  if (rank_ == 0) io::write_text_atomic(run_dir() / "config.json", [&] {
    json c = {{"source", config_.source}, {"name", config_.name}, {"data", to_json(config_.data)}};
    json models = json::array();
    for (const ModelEntry& m : config_.models) models.push_back(to_json(m));
    c["models"] = models;
    c["training"] = config_.training;
    c["evaluation"] = to_json(config_.evaluation);
    return c.dump(2) + "\n";
  }());
  stage_data();
  stage_futures();
  stage_sets();
  stage_curve();
  for (const ModelEntry* m : selected_) {
    if (m->learned()) stage_train(*m);
  }
  ExperimentResult result;
  json stages = json::object();
  if (rank_ == 0) {
    for (const ModelEntry* m : selected_) stage_eval(*m);
    // Models not selected this time but evaluated before under the same inputs count too.
    for (const ModelEntry& m : config_.models) {
      if (std::find(selected_.begin(), selected_.end(), &m) != selected_.end()) continue;
      if (auto done = runner_.complete("eval/" + m.name, json_hash(eval_inputs(m)))) {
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

ExperimentResult run_experiment(const ExperimentConfig& config, const ExperimentOptions& options) {
  if (const std::string p = options.validate(); !p.empty()) throw InputError("experiment: " + p);
  Experiment e(config, options);
  return e.run();
}

}  // namespace covernet::experiment
