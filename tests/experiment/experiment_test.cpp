#include "covernet/experiment/experiment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <stdexcept>

#include "../support/test_paths.hpp"
#include "covernet/viz/canvas.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/eval/off_road.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/experiment/report.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/predict/prediction.hpp"
#include "covernet/predict/submission.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"
#include "covernet/trajset/augment.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "tiny_config.hpp"

namespace covernet::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

ExperimentConfig tiny() {
  return parse_experiment_config(testing::tiny_experiment_config(built_with_training()), "tiny.json");
}

ExperimentOptions options_for(const fs::path& dir) {
  ExperimentOptions o;
  o.run_dir = dir;
  o.show_progress = false;
  return o;
}

std::set<std::string> stages_that(const json& summary, const std::string& state) {
  std::set<std::string> out;
  for (const auto& [stage, s] : summary.at("stages").items()) {
    if (s == state) out.insert(stage);
  }
  return out;
}

// One full run shared by the tests below (the pipeline is the slow part).
class ExperimentRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(testing::temp_dir("experiment_run"));
    first_ = new json(run_experiment(tiny(), options_for(*dir_)).summary);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete first_;
  }
  static fs::path* dir_;
  static json* first_;
};
fs::path* ExperimentRun::dir_ = nullptr;
json* ExperimentRun::first_ = nullptr;

TEST_F(ExperimentRun, WritesEveryReportFileWithOneFiniteRowPerModel) {
  const ExperimentConfig config = tiny();
  const fs::path& d = *dir_;
  for (const char* f : {"results.md", "results.json", "index.html", "figures/coverage_curve.png",
                        "figures/hit_rate_vs_k.png", "figures/examples.png", "figures/set_fixed_eps4.png",
                        "figures/set_fixed_eps8.png", "figures/set_fixed_k8.png", "figures/set_dynamic_eps4_8mps.png",
                        "figures/set_hybrid_eps4_8mps.png", "sets/curve.json", "sets/fixed_eps4.npy",
                        "sets/dynamic_eps4.json", "sets/hybrid_eps4.json"}) {
    // A build without cairo draws no figures (viz::pictures_available); the rest is the same.
    if (std::string(f).starts_with("figures/") && !viz::pictures_available()) {
      EXPECT_FALSE(fs::exists(d / f)) << f;
      continue;
    }
    EXPECT_TRUE(fs::exists(d / f)) << f;
    if (std::string(f).ends_with(".png")) {
      // A PNG signature, not an empty placeholder.
      const std::string bytes = io::read_file(d / f);
      EXPECT_EQ(bytes.substr(1, 3), "PNG") << f;
    }
  }
  const json results = json::parse(io::read_file(d / "results.json"));
  const auto& rows = results.at("rows");
  ASSERT_EQ(rows.size(), config.models.size());
  const std::string md = io::read_file(d / "results.md");
  const std::string html = io::read_file(d / "index.html");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const json& row = rows[i];
    EXPECT_EQ(row.at("model"), config.models[i].name);
    EXPECT_EQ(row.at("n"), 30);  // evaluation.max_samples of a larger val split
    for (const char* key : {"minADE_1", "minADE_5", "minADE_10", "minADE_15", "FDE", "HitRate_5_2m", "MissRate_5_2m",
                            "OffRoadRate"}) {
      ASSERT_TRUE(row.at(key).is_number()) << row.at("model") << " " << key;
      const double v = row.at(key).get<double>();
      EXPECT_TRUE(std::isfinite(v) && v >= 0.0) << row.at("model") << " " << key << " = " << v;
    }
    // minADE_k is a minimum over more modes as k grows.
    EXPECT_LE(row.at("minADE_5").get<double>(), row.at("minADE_1").get<double>());
    EXPECT_LE(row.at("minADE_15").get<double>(), row.at("minADE_10").get<double>());
    // Fig. 6's curve is computed apart from the table: it must agree at k = 5, and grow.
    const auto hits = row.at("hit_rate_by_k").get<std::vector<double>>();
    ASSERT_EQ(hits.size(), 10u);
    EXPECT_DOUBLE_EQ(hits[4], row.at("HitRate_5_2m").get<double>());
    for (std::size_t k = 1; k < hits.size(); ++k) EXPECT_GE(hits[k], hits[k - 1]);
    // A hit (max distance <= 2) and a devkit miss (max distance >= 2) can both hold only
    // at exactly 2 m: with real-valued errors, hit + miss = 1.
    EXPECT_NEAR(row.at("HitRate_5_2m").get<double>() + row.at("MissRate_5_2m").get<double>(), 1.0, 1e-12);
    const std::string label = config.models[i].display_name();
    EXPECT_NE(md.find("| " + label + " |"), std::string::npos) << label;
    std::string escaped;  // index.html escapes HTML's special characters
    for (char c : label) escaped += c == '&' ? std::string("&amp;") : std::string(1, c);
    EXPECT_NE(html.find("<td>" + escaped + "</td>"), std::string::npos) << label;
  }
  // A one-mode baseline: minADE_k does not depend on k.
  EXPECT_EQ(rows[0].at("modes"), 1);
  EXPECT_DOUBLE_EQ(rows[0].at("minADE_1").get<double>(), rows[0].at("minADE_15").get<double>());
  // The oracle picks, per agent, the best of four models that include constant velocity.
  EXPECT_LE(rows[1].at("minADE_1").get<double>(), rows[0].at("minADE_1").get<double>());
  // The table's rows are exactly the models (header + separator + rows).
  const std::string table = markdown_table(rows.get<std::vector<json>>(), 2.0);
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), static_cast<long>(rows.size() + 2));
  EXPECT_NE(md.find(table), std::string::npos);
  // index.html links its figures relatively, and each exists.
  for (const json& f : results.at("figures")) {
    const std::string file = f.at("file");
    EXPECT_NE(html.find("src=\"" + file + "\""), std::string::npos) << file;
    EXPECT_TRUE(fs::exists(d / file)) << file;
  }
  // The sets: fixed_k8 has at most 8 elements; coverage grows with epsilon.
  for (const json& s : results.at("sets")) {
    if (s.at("name") == "fixed_k8") {
      EXPECT_LE(s.at("k").get<int>(), 8);
      EXPECT_EQ(trajset::read_trajectory_set(d / "sets/fixed_k8.npy").size(), s.at("k").get<std::size_t>());
    }
    const auto& cov = s.at("val_coverage");
    EXPECT_LE(cov[0].at("covered").get<double>(), cov[1].at("covered").get<double>());
  }
  // The curve: a larger epsilon never needs more trajectories.
  const json curve = json::parse(io::read_file(d / "sets/curve.json"));
  EXPECT_GE(curve.at("fixed")[0].get<int>(), curve.at("fixed")[1].get<int>());
  // The JSON summary: every stage ran the first time.
  EXPECT_TRUE(stages_that(*first_, "skipped").empty());
  ASSERT_EQ(first_->at("rows").size(), config.models.size());
  for (std::size_t i = 0; i < config.models.size(); ++i) {
    EXPECT_EQ(first_->at("rows")[i].at("model"), config.models[i].name);  // config order
  }
}

TEST_F(ExperimentRun, TheReportNamesTheSelectionAndTheEvaluationSplit) {
  const fs::path& d = *dir_;
  const json results = json::parse(io::read_file(d / "results.json"));
  EXPECT_EQ(results.at("splits"), json::parse(R"({"train": "train", "select": "train_val", "eval": "val",
                                                  "allow_selection_on_eval_split": false, "derived": {}})"));
  EXPECT_NE(io::read_file(d / "results.md")
                .find("evaluated on the val split (synth data); models fitted on the train split, their best epoch "
                      "selected on the train_val split."),
            std::string::npos);
  // The world: three scenes, one per split, none shared.
  EXPECT_EQ(json::parse(io::read_file(d / "data/world/maps/prediction/splits.json")),
            json::parse(R"({"train": ["synth-0000"], "train_val": ["synth-0001"], "val": ["synth-0002"]})"));
  const json& data = results.at("data").at("data");
  EXPECT_EQ(data.at("select_scenes"), 1);
  EXPECT_GT(data.at("select_samples").get<int>(), 0);
  if (built_with_training()) {
    // The learned model picked its best epoch on train_val, kept apart from val.
    const json tc = json::parse(io::read_file(d / "models/covernet_eps8/train_config.json"));  // one run: no seed folder
    EXPECT_EQ(tc.at("data").at("select_split"), "train_val");
    EXPECT_EQ(tc.at("data").at("val_split"), "val");
    // ... on this machine, as its training stage recorded.
    EXPECT_EQ(results.at("trained_on").at("train/covernet_eps8"), machine_record());
  }
  EXPECT_EQ(results.at("machine"), machine_record());
}

TEST_F(ExperimentRun, PredictionsAreValidSubmissions) {
  const json results = json::parse(io::read_file(*dir_ / "results.json"));
  for (const json& row : results.at("rows")) {
    const auto predictions = predict::read_submission(*dir_ / row.at("predictions").get<std::string>());
    EXPECT_EQ(predictions.size(), 30u);
    for (const auto& p : predictions) EXPECT_EQ(p.num_modes(), row.at("modes").get<std::size_t>() > 25 ? 25 : row.at("modes").get<std::size_t>());
  }
}

TEST_F(ExperimentRun, ARerunSkipsEveryFinishedStage) {
  const json again = run_experiment(tiny(), options_for(*dir_)).summary;
  EXPECT_TRUE(stages_that(again, "ran").empty()) << again.dump();
  EXPECT_EQ(stages_that(again, "skipped"), stages_that(*first_, "ran"));
  EXPECT_EQ(again.at("rows"), first_->at("rows"));
}

TEST_F(ExperimentRun, AChangedEvaluationRerunsOnlyEvaluationAndReport) {
  const fs::path d = testing::temp_dir("experiment_change");
  fs::copy(*dir_, d, fs::copy_options::recursive);
  json j = testing::tiny_experiment_config(built_with_training());
  j["evaluation"]["max_samples"] = 20;
  const json summary = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  std::set<std::string> expected_ran = {"report"};
  for (const auto& m : tiny().models) expected_ran.insert("eval/" + m.name);
  EXPECT_EQ(stages_that(summary, "ran"), expected_ran);
  EXPECT_EQ(summary.at("rows")[0].at("n"), 20);
  fs::remove_all(d);
}

// evaluation.on_road_first reruns only the evaluations, says so in the report, and every
// submitted prediction then ranks its on-road modes before its off-road ones, checked here
// mode by mode on the world's own drivable area; a model with one mode keeps it as it was.
TEST_F(ExperimentRun, OnRoadFirstRanksEveryModelsOnRoadModesFirst) {
  const fs::path d = testing::temp_dir("experiment_on_road");
  fs::copy(*dir_, d, fs::copy_options::recursive);
  json j = testing::tiny_experiment_config(built_with_training());
  j["evaluation"]["on_road_first"] = true;
  const json summary = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  std::set<std::string> expected_ran = {"report"};
  for (const auto& m : tiny().models) expected_ran.insert("eval/" + m.name);
  EXPECT_EQ(stages_that(summary, "ran"), expected_ran);
  EXPECT_NE(io::read_file(d / "results.md").find("conditioned on the drivable area"), std::string::npos);
  const json results = json::parse(io::read_file(d / "results.json"));
  EXPECT_EQ(results.at("evaluation").at("on_road_first"), true);
  eval::DrivableAreaCache areas(d / "data/world", "");
  const data::nuscenes::Tables tables = data::nuscenes::Tables::load(d / "data/world", "v1.0-synth");
  const data::nuscenes::PredictHelper helper(tables);
  const auto map_of = [&](const std::string& token) { return helper.agent_sample(token).map_name; };
  for (const json& row : results.at("rows")) {
    const std::string file = row.at("predictions").get<std::string>();
    const auto ours = predict::read_submission(d / file), before = predict::read_submission(*dir_ / file);
    ASSERT_EQ(ours.size(), before.size());
    std::size_t on_road_now = 0, on_road_before = 0;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      const eval::DrivableArea& area = *areas.get(map_of(ours[i].token()));
      bool seen_off_road = false;
      for (std::size_t k : predict::modes_by_probability(ours[i].probabilities)) {
        const bool off = eval::mode_off_road(ours[i].modes[k], area);
        EXPECT_FALSE(seen_off_road && !off) << row.at("model") << " " << ours[i].token() << ": an on-road mode ranks "
                                            << "after an off-road one";
        seen_off_road |= off;
        on_road_now += off ? 0 : 1;
      }
      for (const auto& mode : before[i].modes) on_road_before += eval::mode_off_road(mode, area) ? 0 : 1;
      if (row.at("modes") == 1) {
        EXPECT_EQ(ours[i].modes, before[i].modes) << row.at("model");
      }
    }
    // The whole set is searched: at least as many of the kept modes are on the road.
    EXPECT_GE(on_road_now, on_road_before) << row.at("model");
  }
  fs::remove_all(d);
}

// sets.hybrid_keep_redundant: the hybrid set and the curve are built again with the joint
// greedy's redundant picks kept, so they are never smaller; no other set is touched.
TEST_F(ExperimentRun, KeepingRedundantPicksRebuildsOnlyTheHybridSetAndTheCurve) {
  const fs::path d = testing::temp_dir("experiment_keep_redundant");
  fs::copy(*dir_, d, fs::copy_options::recursive);
  json j = testing::tiny_experiment_config(built_with_training());
  j["sets"]["hybrid_keep_redundant"] = true;
  const json summary = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  EXPECT_EQ(stages_that(summary, "ran"), (std::set<std::string>{"set/hybrid_eps4", "curve", "report"}));
  const auto done = [](const fs::path& run, const std::string& stage) {
    return json::parse(io::read_file(run / "stages" / (stage + ".done.json"))).at("summary");
  };
  const json kept = done(d, "set.hybrid_eps4"), dropped = done(*dir_, "set.hybrid_eps4");
  EXPECT_GE(kept.at("k").get<std::size_t>(), dropped.at("k").get<std::size_t>());
  EXPECT_EQ(trajset::read_dynamic_set(d / "sets" / "hybrid_eps4.json").size(), kept.at("k").get<std::size_t>());
  const json curve_kept = done(d, "curve"), curve_dropped = done(*dir_, "curve");
  for (std::size_t e = 0; e < curve_kept.at("joint").size(); ++e) {
    EXPECT_GE(curve_kept.at("joint")[e].get<std::size_t>(), curve_dropped.at("joint")[e].get<std::size_t>());
    EXPECT_EQ(curve_kept.at("fixed")[e], curve_dropped.at("fixed")[e]);
  }
  fs::remove_all(d);
}

// A finished study's train or val futures and their speeds (RUN_DIR/sets/<prefix>_*.npy).
std::pair<trajset::TrajectorySet, std::vector<float>> study_futures(const fs::path& run_dir, const std::string& prefix) {
  const io::NpyArray<float> states = io::read_npy_f32(run_dir / "sets" / (prefix + "_states.npy"));
  trajset::TrajectorySet futures = trajset::read_trajectory_set(run_dir / "sets" / (prefix + "_futures.npy"));
  std::vector<float> speeds = trajset::speeds_from_states(states.values, futures.size(), prefix);
  return {std::move(futures), std::move(speeds)};
}

TEST_F(ExperimentRun, SetFilesJoinTheStudyNextToTheSetsItBuilds) {
  const fs::path d = testing::temp_dir("experiment_set_files");
  fs::copy(*dir_, d, fs::copy_options::recursive);
  // The study's own fixed and hybrid sets, as a user would bring files of theirs.
  const fs::path mine = testing::temp_dir("experiment_user_sets");
  fs::copy_file(d / "sets" / "fixed_eps8.npy", mine / "mine.npy");
  fs::copy_file(d / "sets" / "hybrid_eps4.json", mine / "mine.json");
  // A speed-conditioned set of the study's train futures (trajset speed), two bins.
  auto futures_of = [&](const std::string& prefix) { return study_futures(d, prefix); };
  const auto [train_futures, train_speeds] = futures_of("train");
  trajset::SpeedConditionedOptions so;
  so.edges_mps = {5.0};
  so.min_candidates = 1;
  so.epsilon_m = 4.0;
  so.show_progress = false;
  const trajset::SpeedConditionedSet speed_set =
      trajset::build_speed_conditioned_set(train_futures, train_speeds, {}, so);
  ASSERT_EQ(speed_set.bins.size(), 2u);
  trajset::write_speed_conditioned_set(mine / "speed.json", speed_set);
  json j = testing::tiny_experiment_config(built_with_training());
  j["sets"]["files"] = {{{"name", "user_fixed"}, {"path", (mine / "mine.npy").string()}},
                        {{"name", "user_hybrid"}, {"path", (mine / "mine.json").string()}},
                        {{"name", "user_speed"}, {"path", (mine / "speed.json").string()}}};
  const json summary = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  // Only the file sets and the report are new work.
  EXPECT_EQ(stages_that(summary, "ran"),
            (std::set<std::string>{"set/user_fixed", "set/user_hybrid", "set/user_speed", "report"}));
  auto record = [&](const std::string& stage) {
    return json::parse(io::read_file(d / "stages" / (stage + ".done.json"))).at("summary");
  };
  // The same sets, measured on the same val futures: the same sizes and coverage.
  const json built_fixed = record("set.fixed_eps8"), user_fixed = record("set.user_fixed");
  EXPECT_EQ(user_fixed.at("k"), built_fixed.at("k"));
  EXPECT_EQ(user_fixed.at("val_coverage"), built_fixed.at("val_coverage"));
  EXPECT_EQ(user_fixed.at("kind"), "fixed");
  const json built_hybrid = record("set.hybrid_eps4"), user_hybrid = record("set.user_hybrid");
  EXPECT_EQ(user_hybrid.at("kind"), "hybrid");
  EXPECT_EQ(user_hybrid.at("k"), built_hybrid.at("k"));
  EXPECT_EQ(user_hybrid.at("val_coverage"), built_hybrid.at("val_coverage"));
  EXPECT_NE(io::read_file(d / "results.md").find("| user_hybrid | hybrid |"), std::string::npos);
  // The speed-conditioned set: K is its largest bin, and each val agent is measured
  // against its own speed's bin, as coverage_of_speed_conditioned_set does.
  const json user_speed = record("set.user_speed");
  EXPECT_EQ(user_speed.at("kind"), "speed_conditioned");
  EXPECT_EQ(user_speed.at("k"), speed_set.max_size());
  EXPECT_EQ(user_speed.at("bins"), 2);
  const auto [val_futures, val_speeds] = futures_of("val");
  const std::vector<double> at = tiny().sets.coverage_epsilons_m;
  const trajset::StateCoverage expected =
      trajset::coverage_of_speed_conditioned_set(speed_set, val_futures, val_speeds, at, trajset::Metric::kMax, false);
  EXPECT_DOUBLE_EQ(user_speed.at("elements_per_agent_mean").get<double>(), expected.mean_elements);
  ASSERT_EQ(user_speed.at("val_coverage").size(), at.size());
  for (std::size_t i = 0; i < at.size(); ++i) {
    EXPECT_DOUBLE_EQ(user_speed.at("val_coverage")[i].at("covered").get<double>(), expected.covered[i]);
  }
  EXPECT_NE(io::read_file(d / "results.md").find("| user_speed | speed_conditioned |"), std::string::npos);
  EXPECT_TRUE(fs::exists(d / "sets" / "user_speed.json"));
  // A name used twice, or a file that is not a set, is refused naming the field.
  j["sets"]["files"] = {{{"name", "fixed_eps8"}, {"path", (mine / "mine.npy").string()}}};
  try {
    parse_experiment_config(j, "tiny.json");
    ADD_FAILURE() << "a set name used twice was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tiny.json: sets.files: set name 'fixed_eps8' is used twice"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(d);
  fs::remove_all(mine);
}

TEST_F(ExperimentRun, SpeedConditionedSetsAreBuiltByTheStudy) {
  const fs::path d = testing::temp_dir("experiment_speed_sets");
  fs::copy(*dir_, d, fs::copy_options::recursive);
  json j = testing::tiny_experiment_config(built_with_training());
  j["sets"]["speed_epsilons_m"] = {4};
  j["sets"]["speed"] = {{"mirror", true}, {"scales", {1.1}}};
  const json summary = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  EXPECT_EQ(stages_that(summary, "ran"), (std::set<std::string>{"set/speed_eps4", "report"}));
  const json built = json::parse(io::read_file(d / "stages" / "set.speed_eps4.done.json")).at("summary");
  // The same set built by hand from the study's train futures, augmented the same way
  // (x2 mirrored, x2 scaled), measured on its val futures.
  auto futures_of = [&](const std::string& prefix) { return study_futures(d, prefix); };
  const auto [train_futures, train_speeds] = futures_of("train");
  const auto [val_futures, val_speeds] = futures_of("val");
  trajset::AugmentOptions augment;
  augment.mirror = true;
  augment.scales = {1.1};
  const trajset::AugmentedSpeeds from = trajset::augment_with_speeds(train_futures, train_speeds, augment);
  ASSERT_EQ(from.futures.size(), 4 * train_futures.size());
  trajset::SpeedConditionedOptions so;
  so.epsilon_m = 4.0;
  so.show_progress = false;
  const trajset::SpeedConditionedSet by_hand =
      trajset::build_speed_conditioned_set(from.futures, from.speeds_mps, {}, so);
  EXPECT_EQ(built.at("kind"), "speed_conditioned");
  EXPECT_EQ(built.at("k"), by_hand.max_size());
  EXPECT_EQ(built.at("bins"), by_hand.bins.size());
  EXPECT_EQ(built.at("n_built_from"), from.futures.size());
  const std::vector<double> at = tiny().sets.coverage_epsilons_m;
  const trajset::StateCoverage expected =
      trajset::coverage_of_speed_conditioned_set(by_hand, val_futures, val_speeds, at, trajset::Metric::kMax, false);
  EXPECT_DOUBLE_EQ(built.at("elements_per_agent_mean").get<double>(), expected.mean_elements);
  for (std::size_t i = 0; i < at.size(); ++i) {
    EXPECT_DOUBLE_EQ(built.at("val_coverage")[i].at("covered").get<double>(), expected.covered[i]);
  }
  EXPECT_EQ(trajset::read_speed_conditioned_set(d / "sets" / "speed_eps4.json").max_size(), by_hand.max_size());
  EXPECT_NE(io::read_file(d / "results.md").find("| speed_eps4 | speed_conditioned | 4 |"), std::string::npos);
  // Other options, another set: the stage runs again.
  j["sets"]["speed"]["scales"] = {1.2};
  const json again = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  EXPECT_EQ(stages_that(again, "ran"), (std::set<std::string>{"set/speed_eps4", "report"}));
  // Refined bins: the stage runs again and writes the hand-built set refined the same way.
  j["sets"]["speed"]["refine"] = 2;
  const json refined = run_experiment(parse_experiment_config(j, "tiny.json"), options_for(d)).summary;
  EXPECT_EQ(stages_that(refined, "ran"), (std::set<std::string>{"set/speed_eps4", "report"}));
  augment.scales = {1.2};
  const trajset::AugmentedSpeeds from12 = trajset::augment_with_speeds(train_futures, train_speeds, augment);
  so.refine_iterations = 2;
  const trajset::SpeedConditionedSet refined_by_hand =
      trajset::build_speed_conditioned_set(from12.futures, from12.speeds_mps, {}, so);
  so.refine_iterations = 0;
  const trajset::SpeedConditionedSet plain12 =
      trajset::build_speed_conditioned_set(from12.futures, from12.speeds_mps, {}, so);
  const trajset::SpeedConditionedSet written = trajset::read_speed_conditioned_set(d / "sets" / "speed_eps4.json");
  ASSERT_EQ(written.bins.size(), refined_by_hand.bins.size());
  std::size_t moved = 0;
  for (std::size_t b = 0; b < written.bins.size(); ++b) {
    EXPECT_EQ(written.bins[b].fixed.values(), refined_by_hand.bins[b].fixed.values()) << "bin " << b;
    if (refined_by_hand.bins[b].fixed.values() != plain12.bins[b].fixed.values()) ++moved;
  }
  EXPECT_GT(moved, 0u) << "refinement moved nothing: the check above could not tell";
  fs::remove_all(d);
}

TEST(Experiment, AnInterruptedRunResumesWhereItStopped) {
  const fs::path d = testing::temp_dir("experiment_interrupt");
  ExperimentTestHooks hooks;
  hooks.fail_in_stage = "eval/oracle";  // dies after writing part of its work
  EXPECT_THROW(run_experiment(tiny(), options_for(d), hooks), std::runtime_error);
  EXPECT_TRUE(fs::exists(d / "stages" / "eval.oracle.started.json"));
  EXPECT_FALSE(fs::exists(d / "stages" / "eval.oracle.done.json"));
  EXPECT_TRUE(fs::exists(d / "stages" / "eval.cv.done.json"));
  EXPECT_FALSE(fs::exists(d / "results.md"));
  // A partial stage folder too: one set's output vanished.
  fs::remove(d / "sets" / "fixed_eps4.npy");

  const json summary = run_experiment(tiny(), options_for(d)).summary;
  std::set<std::string> ran = stages_that(summary, "ran");
  std::set<std::string> expected = {"set/fixed_eps4", "eval/oracle", "report"};
  if (built_with_training()) expected.insert("eval/covernet_eps8");  // after oracle in config order
  EXPECT_EQ(ran, expected);
  EXPECT_TRUE(stages_that(summary, "skipped").count("data"));
  EXPECT_TRUE(stages_that(summary, "skipped").count("eval/cv"));
  EXPECT_TRUE(fs::exists(d / "results.md"));
  EXPECT_FALSE(fs::exists(d / "stages" / "eval.oracle.started.json"));
  fs::remove_all(d);
}

TEST(Experiment, OnlyRunsTheNamedModelsAndTheReportListsTheRest) {
  const fs::path d = testing::temp_dir("experiment_only");
  ExperimentOptions o = options_for(d);
  o.only = {"cv"};
  const json summary = run_experiment(tiny(), o).summary;
  EXPECT_EQ(summary.at("rows").size(), 1u);
  EXPECT_FALSE(summary.at("stages").contains("eval/oracle"));
  const json results = json::parse(io::read_file(d / "results.json"));
  EXPECT_EQ(results.at("rows").size(), 1u);
  ASSERT_GE(results.at("pending").size(), 1u);
  EXPECT_EQ(results.at("pending")[0].at("model"), "oracle");
  // Then the other one: the report shows both, cv's evaluation reused.
  o.only = {"oracle"};
  const json second = run_experiment(tiny(), o).summary;
  EXPECT_EQ(second.at("stages").at("report"), "ran");
  const json both = json::parse(io::read_file(d / "results.json"));
  EXPECT_EQ(both.at("rows").size(), 2u);
  o.only = {"nope"};
  EXPECT_THROW(run_experiment(tiny(), o), InputError);
  fs::remove_all(d);
}

TEST(Experiment, ALearnedModelNeedsTheLibtorchBuild) {
  if (built_with_training()) GTEST_SKIP() << "this build has libtorch: the learned model runs in the tests above";
  const fs::path d = testing::temp_dir("experiment_notorch");
  try {
    run_experiment(parse_experiment_config(testing::tiny_experiment_config(true), "tiny.json"), options_for(d));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("model 'covernet_eps8' (kind covernet): this build of covernet has no libtorch"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "stages" / "data.done.json"));  // refused before any work
  fs::remove_all(d);
}

// training.seeds: one training and one evaluation per seed, the model's row their mean
// and spread, every run kept in results.json.
TEST(Experiment, EachSeedTrainsAndTheRowShowsTheirSpread) {
  if (!built_with_training()) GTEST_SKIP() << "this build has no libtorch: no learned model to train per seed";
  json j = testing::tiny_experiment_config(true);
  j["training"]["seeds"] = {0, 1};
  j["models"] = json::array({j["models"][0], j["models"][2]});  // cv, covernet_eps8
  j["evaluation"]["examples"] = 0;
  const ExperimentConfig c = parse_experiment_config(j, "tiny.json");
  const fs::path d = testing::temp_dir("experiment_seeds");
  const json summary = run_experiment(c, options_for(d)).summary;
  for (const char* stage : {"train/covernet_eps8/seed0", "train/covernet_eps8/seed1", "eval/covernet_eps8/seed0",
                            "eval/covernet_eps8/seed1", "eval/covernet_eps8"}) {
    EXPECT_EQ(summary.at("stages").at(stage), "ran") << stage;
  }
  EXPECT_EQ(json::parse(io::read_file(d / "models/covernet_eps8/seed1/train_config.json")).at("seed"), 1);
  const json results = json::parse(io::read_file(d / "results.json"));
  const json& row = results.at("rows").at(1);
  ASSERT_EQ(row.at("model"), "covernet_eps8");
  ASSERT_EQ(row.at("runs").size(), 2u);
  EXPECT_EQ(row.at("seeds"), json::parse("[0, 1]"));
  for (const char* key : {"minADE_1", "minADE_5", "FDE", "HitRate_5_2m"}) {
    // The mean and the sample standard deviation of the two runs, computed here.
    const double a = row.at("runs")[0].at(key).get<double>(), b = row.at("runs")[1].at(key).get<double>();
    EXPECT_DOUBLE_EQ(row.at(key).get<double>(), (a + b) / 2.0) << key;
    EXPECT_NEAR(row.at("std").at(key).get<double>(), std::abs(a - b) / std::sqrt(2.0), 1e-12) << key;
    const auto ci = row.at("ci95").at(key).get<std::vector<double>>();
    EXPECT_LE(ci[0], ci[1]) << key;
  }
  // Each run's per-agent values average to its row's number (evaluate()'s mean).
  const json agents = json::parse(io::read_file(d / "models/covernet_eps8/seed0/per_agent.json"));
  const auto ade5 = agents.at("minADE_5").get<std::vector<double>>();
  ASSERT_EQ(ade5.size(), row.at("runs")[0].at("n").get<std::size_t>());
  double sum = 0.0;
  for (double v : ade5) sum += v;
  EXPECT_NEAR(sum / static_cast<double>(ade5.size()), row.at("runs")[0].at("minADE_5").get<double>(), 1e-9);
  // The physics baseline: one run, an interval but no spread over seeds.
  const json& cv = results.at("rows").at(0);
  EXPECT_FALSE(cv.contains("std"));
  EXPECT_TRUE(cv.at("ci95").contains("minADE_1"));
  EXPECT_NE(io::read_file(d / "results.md").find(" ± "), std::string::npos);
  fs::remove_all(d);
}

// What the config cannot know when it loads (the synthetic world's scene lists) is
// checked against the dataroot before any set is built.
TEST(Experiment, ASelectionSplitSharingScenesWithTrainIsRefusedAtTheDataStage) {
  json j = testing::tiny_experiment_config(false);
  j["data"]["splits"] = {{"hold", {{"from", "train"}, {"scenes", {"synth-0000"}}}}};
  j["data"]["select_split"] = "hold";
  const ExperimentConfig c = parse_experiment_config(j, "tiny.json");
  const fs::path d = testing::temp_dir("experiment_overlap");
  try {
    run_experiment(c, options_for(d));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tiny.json: data.select_split: 'hold' shares 1 of its 1 scenes (synth-0000) "
                                         "with train_split 'train'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "stages" / "futures.done.json"));
  fs::remove_all(d);
}

TEST(Experiment, NuscenesDataNeedsAnExistingDataroot) {
  json j = testing::tiny_experiment_config(false);
  j["data"] = {{"source", "nuscenes"}, {"version", "v1.0-mini"}, {"train_split", "mini_train"}, {"val_split", "mini_val"},
               {"allow_selection_on_eval_split", true}};
  const ExperimentConfig c = parse_experiment_config(j, "mini.json");
  const fs::path d = testing::temp_dir("experiment_nodata");
  try {
    run_experiment(c, options_for(d));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("data.dataroot: not given"), std::string::npos) << e.what();
  }
  ExperimentOptions o = options_for(d);
  o.dataroot_override = d / "missing";
  EXPECT_THROW(run_experiment(c, o), InputError);
  fs::remove_all(d);
}

}  // namespace
}  // namespace covernet::experiment
