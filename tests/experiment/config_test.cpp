#include "covernet/experiment/config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::experiment {
namespace {

using nlohmann::json;

json minimal() {
  return json::parse(R"({"name": "t", "data": {"source": "synth", "scenes": 3, "seed": 3},
                         "models": [{"name": "cv", "kind": "constant_velocity_heading"}]})");
}

// The message of the InputError that parsing `j` throws ("" when it parses).
std::string error_of(const json& j) {
  return testing::input_error_of([&] { parse_experiment_config(j, "cfg.json"); });
}

TEST(ExperimentConfig, MinimalHasTheDocumentedDefaults) {
  const ExperimentConfig c = parse_experiment_config(minimal(), "cfg.json");
  EXPECT_EQ(c.name, "t");
  EXPECT_EQ(c.data.source, DataSource::kSynth);
  EXPECT_EQ(c.data.scenes, 3);
  EXPECT_EQ(c.data.seed, 3u);
  EXPECT_EQ(c.data.version, "v1.0-synth");
  EXPECT_EQ(c.data.train_split, "train");
  EXPECT_EQ(c.data.val_split, "val");
  // The synthetic world holds train_val out of train (select_fraction of its non-val scenes).
  EXPECT_EQ(c.data.select_split, "train_val");
  EXPECT_DOUBLE_EQ(c.data.select_fraction, 0.2);
  EXPECT_FALSE(c.data.allow_selection_on_eval_split);
  EXPECT_EQ(c.sets.fixed_epsilons_m, (std::vector<double>{2, 4, 8}));
  EXPECT_FALSE(c.sets.hybrid_keep_redundant);  // joint hybrids drop redundant picks
  EXPECT_EQ(c.evaluation.hit_k_max, 15);
  EXPECT_EQ(c.evaluation.top_modes, 25);
  EXPECT_FALSE(c.evaluation.on_road_first);  // the paper's protocol
  ASSERT_EQ(c.models.size(), 1u);
  EXPECT_FALSE(c.models[0].learned());
  EXPECT_EQ(c.models[0].display_name(), "cv");
}

TEST(ExperimentConfig, SetNamesFollowTheirParameters) {
  SetsConfig s;
  s.fixed_epsilons_m = {2.5, 8};
  s.fixed_sizes = {16};
  s.dynamic_epsilons_m = {3};
  s.dynamic_sizes = {64};
  s.hybrid_epsilons_m = {4};
  const auto specs = set_specs(s);
  std::vector<std::string> names;
  for (const auto& spec : specs) names.push_back(spec.name);
  EXPECT_EQ(names, (std::vector<std::string>{"fixed_eps2.5", "fixed_eps8", "fixed_k16", "dynamic_eps3",
                                             "dynamic_k64", "hybrid_eps4"}));
  EXPECT_EQ(specs[0].file(), "sets/fixed_eps2.5.npy");
  EXPECT_EQ(specs[3].file(), "sets/dynamic_eps3.json");
  EXPECT_EQ(specs[2].max_size, 16);
  EXPECT_EQ(specs[4].max_size, 64);
  EXPECT_DOUBLE_EQ(specs[4].epsilon_m, s.dynamic_sizes_epsilon_m);
}

TEST(ExperimentConfig, LearnedModelsNameTheirSet) {
  json j = minimal();
  j["models"].push_back({{"name", "cn"}, {"kind", "covernet"}, {"set", "fixed_eps4"}});
  j["models"].push_back({{"name", "mtp3"}, {"kind", "mtp"}, {"num_modes", 3}});
  const ExperimentConfig c = parse_experiment_config(j, "cfg.json");
  EXPECT_TRUE(c.find_model("cn")->learned());
  EXPECT_EQ(c.find_model("mtp3")->num_modes, 3);

  j["models"][1]["set"] = "fixed_eps5";
  const std::string e = error_of(j);
  EXPECT_NE(e.find("cfg.json: models[1].set: 'fixed_eps5' is not a set"), std::string::npos) << e;
  EXPECT_NE(e.find("fixed_eps2, fixed_eps4, fixed_eps8"), std::string::npos) << e;
}

TEST(ExperimentConfig, ErrorsNameTheFileAndTheField) {
  struct Case {
    std::string patch;  // JSON merge patch onto minimal()
    std::string expected;
  };
  const Case cases[] = {
      {R"({"data": {"source": "carla"}})", "cfg.json: data.source: 'carla' is not one of synth, nuscenes"},
      {R"({"data": {"scenes": 1}})", "data.scenes"},
      {R"({"data": {"scenes": 2}})", "cfg.json: data.scenes: 2: a train, a train_val (selection) and a val scene need >= 3"},
      {R"({"data": {"select_fraction": 1}})", "cfg.json: data.select_fraction: 1 must be < 1"},
      {R"({"data": {"select_split": "val"}})", "cfg.json: data.select_split: 'val' is the val_split too: the best "
                                             "epoch would be picked on the evaluation split (set "
                                             "allow_selection_on_eval_split to true"},
      {R"({"data": {"select_split": "train"}})", "cfg.json: data.select_split: 'train' is the train_split too"},
      {R"({"data": {"val_split": "train"}})", "cfg.json: data.val_split: 'train' is the train_split too"},
      {R"({"data": {"select_split": ""}})", "cfg.json: data.select_split: must not be empty"},
      {R"({"training": {"data": {"select_split": "val"}}})", "training.data.select_split: is set by the experiment"},
      {R"({"training": {"data": {"splits": {}}}})", "training.data.splits: is set by the experiment"},
      {R"({"data": {"sceens": 4}})", "cfg.json: data.sceens: unknown field"},
      {R"({"data": {"source": "nuscenes", "scenes": null, "seed": null}})", "data.version: is required"},
      {R"({"sets": {"fixed_epsilons_m": [2, -1]}})", "sets.fixed_epsilons_m[1]: -1 must be > 0"},
      {R"({"sets": {"fixed_epsilons_m": [2, 2]}})", "sets.fixed_epsilons_m[1]: 2 is listed twice"},
      {R"({"sets": {"fixed_sizes": [0]}})", "sets.fixed_sizes[0]"},
      {R"({"sets": {"hybrid_keep_redundant": 1}})", "cfg.json: sets.hybrid_keep_redundant: expected true or false, got 1"},
      {R"({"evaluation": {"top_modes": 30}})", "evaluation.top_modes: 30 must be <= 25"},
      {R"({"evaluation": {"hit_k_max": 20, "top_modes": 10}})", "evaluation.hit_k_max: 20 must be <= top_modes"},
      {R"({"evaluation": {"on_road_first": true, "off_road": false}})", "evaluation.on_road_first: needs \"off_road\": true"},
      {R"({"evaluation": {"example_models": ["nope"]}})", "evaluation.example_models: 'nope'"},
      {R"({"evaluation": {"max_samples": -3}})", "evaluation.max_samples: -3 must be >= 0"},
      {R"({"name": "../up"})", "name: '../up' cannot be a file name"},
      {R"({"models": []})", "models: is required"},
      {R"({"training": {"data": {"dataroot": "/x"}}})", "training.data.dataroot: is set by the experiment"},
      {R"({"extra": 1})", "cfg.json: extra: unknown field"},
      // Integers no int holds are refused, not wrapped (4294967297 would become 1).
      {R"({"data": {"scenes": 4294967297}})", "data.scenes: 4294967297 is out of range (at most 2147483647)"},
      {R"({"data": {"seed": 18446744073709551615}})", "data.seed: 18446744073709551615 is out of range"},
      // Values are quoted cut short, and control bytes shown.
      {R"({"name": ["a very long list", 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21,
                    22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40]})",
       R"(name: expected a string, got ["a very long list",1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20,21,22,23,...)"},
      {R"({"\u0001": 1})", "cfg.json: \\x01: unknown field"},
  };
  for (const Case& c : cases) {
    json j = minimal();
    j.merge_patch(json::parse(c.patch));
    const std::string e = error_of(j);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.patch << " -> '" << e << "'";
  }
}

json mini_config() {
  json j = minimal();
  j["data"] = json::parse(R"({"source": "nuscenes", "version": "v1.0-mini",
    "splits": {"mini_select": {"from": "mini_train", "scenes": ["scene-1077", "scene-1094"]},
               "mini_fit": {"from": "mini_train", "except_scenes": ["scene-1077", "scene-1094"]}},
    "train_split": "mini_fit", "select_split": "mini_select", "val_split": "mini_val"})");
  return j;
}

TEST(ExperimentConfig, SelectionSplitIsHeldOutAndRefusedOnTheEvaluationSplit) {
  const ExperimentConfig c = parse_experiment_config(mini_config(), "cfg.json");
  EXPECT_EQ(c.data.select_split, "mini_select");
  ASSERT_EQ(c.data.splits.size(), 2u);
  // A config that names no selection split and trains on something other than train
  // has nothing held out: refused, saying how to fix it.
  json legacy = minimal();
  legacy["data"] = {{"source", "nuscenes"}, {"version", "v1.0-mini"}, {"train_split", "mini_train"}, {"val_split", "mini_val"}};
  std::string e = error_of(legacy);
  EXPECT_NE(e.find("cfg.json: data.select_split: is required: the split the best epoch is picked on, held out of "
                   "train_split 'mini_train' and apart from val_split 'mini_val'"),
            std::string::npos)
      << e;
  // ... unless it asks to select on the evaluation split.
  legacy["data"]["allow_selection_on_eval_split"] = true;
  EXPECT_EQ(parse_experiment_config(legacy, "cfg.json").data.select_split, "mini_val");
  // nuScenes trainval: train_val is the default selection split of train.
  json paper = minimal();
  paper["data"] = {{"source", "nuscenes"}, {"version", "v1.0-trainval"}};
  EXPECT_EQ(parse_experiment_config(paper, "cfg.json").data.select_split, "train_val");
  // Fitted on the scenes it selects on.
  json overlap = mini_config();
  overlap["data"]["train_split"] = "mini_train";
  e = error_of(overlap);
  EXPECT_NE(e.find("cfg.json: data.select_split: 'mini_select' shares 2 of its 2 scenes (scene-1077, scene-1094) "
                   "with train_split 'mini_train'"),
            std::string::npos)
      << e;
  // A scene the base split does not hold: the file, the field and the scene.
  json unknown = mini_config();
  unknown["data"]["splits"]["mini_select"]["scenes"][1] = "scene-0103";
  e = error_of(unknown);
  EXPECT_NE(e.find("cfg.json: data.splits.mini_select.scenes[1]: 'scene-0103' is not a scene of split 'mini_train' "
                   "(scene-0061, scene-0553, "),
            std::string::npos)
      << e;
  unknown = mini_config();
  unknown["data"]["splits"]["mini_fit"]["except_scenes"][0] = "scene-0916";
  e = error_of(unknown);
  EXPECT_NE(e.find("cfg.json: data.splits.mini_fit.except_scenes[0]: 'scene-0916' is not a scene of split 'mini_train'"),
            std::string::npos)
      << e;
}

TEST(ExperimentConfig, LearnedModelsSelectOnTheSelectionSplit) {
  json j = mini_config();
  j["models"].push_back({{"name", "mtp3"}, {"kind", "mtp"}, {"num_modes", 3}});
  const ExperimentConfig c = parse_experiment_config(j, "cfg.json");
  const config::TrainConfig& t = c.find_model("mtp3")->training;
  EXPECT_EQ(t.train_split, "mini_fit");
  EXPECT_EQ(t.selection_split(), "mini_select");
  EXPECT_EQ(t.val_split, "mini_val");
  ASSERT_EQ(t.splits.size(), 2u);
  EXPECT_EQ(to_json(c).at("data").at("select_split"), "mini_select");
  EXPECT_EQ(to_json(c).at("data").at("splits"), j["data"]["splits"]);
}

TEST(ExperimentConfig, TrainingSeedsGiveOneRunPerSeed) {
  json j = minimal();
  j["training"] = {{"seeds", {0, 1, 2}}};
  j["models"].push_back({{"name", "mtp3"}, {"kind", "mtp"}, {"num_modes", 3}});
  j["models"].push_back({{"name", "mtp1"}, {"kind", "mtp"}, {"num_modes", 1}, {"training", {{"seed", 7}}}});
  j["models"].push_back({{"name", "mtp2"}, {"kind", "mtp"}, {"num_modes", 2}, {"training", {{"seeds", {4, 5}}}}});
  const ExperimentConfig c = parse_experiment_config(j, "cfg.json");
  EXPECT_EQ(c.training_seeds, (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_EQ(c.find_model("mtp3")->seeds, (std::vector<std::uint64_t>{0, 1, 2}));
  EXPECT_TRUE(c.find_model("mtp1")->seeds.empty());  // its own seed: one run
  EXPECT_EQ(c.find_model("mtp1")->training.seed, 7u);
  EXPECT_EQ(c.find_model("mtp2")->seeds, (std::vector<std::uint64_t>{4, 5}));
  EXPECT_TRUE(c.find_model("cv")->seeds.empty());
  // A single "seed" keeps meaning one run.
  json one = minimal();
  one["training"] = {{"seed", 3}};
  one["models"].push_back({{"name", "mtp3"}, {"kind", "mtp"}, {"num_modes", 3}});
  const ExperimentConfig single = parse_experiment_config(one, "cfg.json");
  EXPECT_TRUE(single.find_model("mtp3")->seeds.empty());
  EXPECT_EQ(single.find_model("mtp3")->training.seed, 3u);
  // Mistakes name the field.
  j["training"] = {{"seeds", {0, 0}}};
  EXPECT_NE(error_of(j).find("cfg.json: training.seeds[1]: 0 is listed twice"), std::string::npos) << error_of(j);
  j["training"] = {{"seeds", json::array()}};
  EXPECT_NE(error_of(j).find("cfg.json: training.seeds: must list at least one seed"), std::string::npos) << error_of(j);
  j["training"] = {{"seeds", {1}}, {"seed", 1}};
  EXPECT_NE(error_of(j).find("cfg.json: training.seeds: give one of \"seed\" (one run) and \"seeds\""), std::string::npos)
      << error_of(j);
  j["training"] = {{"seeds", {-1}}};
  EXPECT_NE(error_of(j).find("cfg.json: training.seeds[0]: -1 is not an integer in [0, 2147483647]"), std::string::npos)
      << error_of(j);
}

TEST(ExperimentConfig, ModelEntriesAreChecked) {
  struct Case {
    json model;
    std::string expected;
  };
  const Case cases[] = {
      {{{"name", "x"}, {"kind", "lstm"}}, "models[1].kind: 'lstm' is not one of constant_velocity_heading"},
      {{{"name", "x/y"}, {"kind", "physics_oracle"}}, "models[1].name: 'x/y' cannot be a file name"},
      {{{"name", "cv"}, {"kind", "physics_oracle"}}, "models[1].name: 'cv' is used twice"},
      {{{"name", "x"}, {"kind", "covernet"}}, "models[1].set: is required for kind covernet"},
      {{{"name", "x"}, {"kind", "mtp"}}, "models[1].num_modes: is required for kind mtp"},
      {{{"name", "x"}, {"kind", "mtp"}, {"num_modes", 0}}, "models[1].num_modes: 0 must be >= 1"},
      {{{"name", "x"}, {"kind", "multipath"}, {"set", "fixed_eps4"}, {"num_modes", 16}},
       "models[1].num_modes: is given by the set"},
      {{{"name", "x"}, {"kind", "physics_oracle"}, {"training", {{"epochs", 1}}}}, "models[1].training: is not used"},
      {{{"name", "x"}, {"kind", "covernet"}, {"set", "fixed_eps4"}, {"model", {{"kind", "mtp"}}}},
       "models[1].model.kind: is set by the experiment"},
      {{{"name", "x"}, {"kind", "covernet"}, {"set", "fixed_eps4"}, {"colour", "red"}}, "models[1].colour: unknown field"},
  };
  for (const Case& c : cases) {
    json j = minimal();
    j["models"].push_back(c.model);
    const std::string e = error_of(j);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.model.dump() << " -> '" << e << "'";
  }
}

TEST(ExperimentConfig, ShippedConfigsParse) {
  for (const char* name : {"demo", "world-table1", "nuscenes-mini", "nuscenes-paper"}) {
    const std::string path = std::string(COVERNET_SOURCE_DIR) + "/configs/" + name + ".json";
    const ExperimentConfig c = load_experiment_config(path);
    EXPECT_FALSE(c.models.empty()) << path;
    bool has_covernet = false, has_baseline = false;
    for (const auto& m : c.models) {
      has_covernet = has_covernet || m.kind == PredictorKind::kCoverNet;
      has_baseline = has_baseline || m.kind == PredictorKind::kConstantVelocityHeading;
    }
    EXPECT_TRUE(has_covernet) << path;
    EXPECT_TRUE(has_baseline) << path;
    // Fitted, selection and evaluation splits: three different splits.
    EXPECT_NE(c.data.select_split, c.data.val_split) << path;
    EXPECT_NE(c.data.select_split, c.data.train_split) << path;
    EXPECT_FALSE(c.data.allow_selection_on_eval_split) << path;
  }
  // world-table1: the paper's ranking on the built-in world, every learned model of it
  // (MTP, MultiPath, CoverNet on a fixed, a dynamic and a hybrid set) over three seeds.
  const ExperimentConfig t1 = load_experiment_config(std::string(COVERNET_SOURCE_DIR) + "/configs/world-table1.json");
  EXPECT_EQ(t1.data.source, DataSource::kSynth);
  std::vector<std::string> covernet_sets;
  for (const char* name : {"mtp_3", "multipath_16", "covernet_fixed_eps4", "covernet_dynamic", "covernet_hybrid"}) {
    const ModelEntry* m = t1.find_model(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(m->seeds, (std::vector<std::uint64_t>{0, 1, 2})) << name;
    if (m->kind == PredictorKind::kCoverNet) covernet_sets.push_back(m->set);
  }
  EXPECT_EQ(covernet_sets, (std::vector<std::string>{"fixed_eps4", "dynamic_eps3", "hybrid_eps4"}));
  // The shipped nuScenes protocols share no scene between their splits (the challenge's
  // lists, computed here from the official scene lists, independently of the config).
  namespace ns = data::nuscenes;
  const ExperimentConfig mini = load_experiment_config(std::string(COVERNET_SOURCE_DIR) + "/configs/nuscenes-mini.json");
  const std::vector<std::string> held_out = {"scene-1077", "scene-1094"};
  EXPECT_EQ(ns::split_scenes("/nonexistent", mini.data.select_split, nullptr, mini.data.splits), held_out);
  const auto fit = ns::split_scenes("/nonexistent", mini.data.train_split, nullptr, mini.data.splits);
  EXPECT_EQ(fit.size(), 6u);
  EXPECT_TRUE(ns::shared_scenes(fit, held_out).empty());
  EXPECT_EQ(mini.data.val_split, "mini_val");
  // mini pretrains a hybrid CoverNet on a built-in world of its own, on the study's set,
  // and fine-tunes it on mini_fit.
  const ModelEntry* pretrain = mini.find_model("covernet_hybrid_pretrain");
  const ModelEntry* finetuned = mini.find_model("covernet_hybrid_finetuned");
  ASSERT_NE(pretrain, nullptr);
  ASSERT_NE(finetuned, nullptr);
  ASSERT_TRUE(pretrain->data.has_value());
  EXPECT_EQ(pretrain->data->source, DataSource::kSynth);
  EXPECT_FALSE(finetuned->data.has_value());
  EXPECT_EQ(finetuned->init_from, "covernet_hybrid_pretrain");
  EXPECT_EQ(finetuned->set, pretrain->set);  // the head transfers whole
  EXPECT_EQ(finetuned->training.init.load, config::InitLoad::kAll);
  // Three seeds for MTP, MultiPath and the CoverNets the goals name; one pretraining run
  // (each fine-tune seed starts from it) and one fixed eps = 8 run, to fit 45 minutes.
  const std::vector<std::uint64_t> three = {0, 1, 2};
  for (const char* name : {"mtp_3", "multipath_16", "covernet_fixed_eps4", "covernet_hybrid", "covernet_hybrid_finetuned"}) {
    ASSERT_NE(mini.find_model(name), nullptr) << name;
    EXPECT_EQ(mini.find_model(name)->seeds, three) << name;
  }
  EXPECT_TRUE(pretrain->seeds.empty());
  EXPECT_TRUE(mini.find_model("covernet_fixed_eps8")->seeds.empty());
  EXPECT_TRUE(mini.evaluation.on_road_first);  // measured there (README); the paper's config keeps its protocol
  const ExperimentConfig paper_splits =
      load_experiment_config(std::string(COVERNET_SOURCE_DIR) + "/configs/nuscenes-paper.json");
  EXPECT_EQ(paper_splits.data.train_split, "train");
  EXPECT_EQ(paper_splits.data.select_split, "train_val");
  EXPECT_EQ(paper_splits.data.val_split, "val");
  const ExperimentConfig paper = load_experiment_config(std::string(COVERNET_SOURCE_DIR) + "/configs/nuscenes-paper.json");
  EXPECT_EQ(paper.data.source, DataSource::kNuScenes);
  EXPECT_EQ(paper.training.model.backbone, config::Backbone::kResNet50);
  EXPECT_DOUBLE_EQ(paper.training.lr, 1e-4);
  EXPECT_EQ(paper.training.batch_size, 64);
  EXPECT_FALSE(paper.evaluation.on_road_first);
  // Every learned model's training config is typed and complete when the config loads.
  const ModelEntry* mtp = paper.find_model("mtp_16");
  ASSERT_NE(mtp, nullptr);
  EXPECT_EQ(mtp->training.model.kind, config::ModelKind::kMtp);
  EXPECT_EQ(mtp->training.model.num_modes, 16);
  EXPECT_EQ(mtp->training.model.backbone, config::Backbone::kResNet50);
  EXPECT_EQ(mtp->training.model.input_rows, mtp->training.raster.rows());
  EXPECT_EQ(mtp->training.validate(), "");
  // The paper's Table 1 rows: MTP 1, 3, 16, 64; MultiPath 16, 64 fixed and dynamic;
  // CoverNet fixed at 8, 5, 4, 3, 2 m, dynamic at 3 m, hybrid.
  for (const char* m : {"mtp_1", "mtp_3", "mtp_16", "mtp_64", "multipath_16", "multipath_64", "multipath_dyn_16",
                        "multipath_dyn_64", "covernet_fixed_eps8", "covernet_fixed_eps5", "covernet_fixed_eps4",
                        "covernet_fixed_eps3", "covernet_fixed_eps2", "covernet_dynamic_eps3", "covernet_hybrid"}) {
    EXPECT_NE(paper.find_model(m), nullptr) << m;
  }
}

// A typo in any model's training block fails when the config loads (not when that model's
// training stage starts, hours into a run), naming the field by its full path.
TEST(ExperimentConfig, ATrainingBlockIsCheckedWhenTheConfigLoads) {
  const std::string path = std::string(COVERNET_SOURCE_DIR) + "/configs/nuscenes-paper.json";
  json paper = json::parse(io::read_file(path));
  std::size_t last = paper["models"].size() - 1;
  ASSERT_TRUE(paper["models"][last].value("kind", "") == "covernet") << "the paper's last row is CoverNet, hybrid";
  json typo = paper;
  typo["models"][last]["training"] = {{"optimizer", {{"lrr", 0.1}}}};
  const std::string at = "models[" + std::to_string(last) + "]";
  std::string e = error_of(typo);
  EXPECT_NE(e.find("cfg.json: " + at + ".training.optimizer.lrr: unknown field"), std::string::npos) << e;
  json bad = paper;
  bad["models"][last]["training"] = {{"optimizer", {{"lr", -1.0}}}};
  e = error_of(bad);
  EXPECT_NE(e.find("cfg.json: " + at + ": '"), std::string::npos) << e;
  EXPECT_NE(e.find("optimizer.lr = -1.000000: must be > 0"), std::string::npos) << e;
  json defaults = paper;
  defaults["training"]["schedule"]["lr_drop_epoch"] = {5};
  e = error_of(defaults);
  EXPECT_NE(e.find("cfg.json: training.schedule.lr_drop_epoch: unknown field"), std::string::npos) << e;
  json model = paper;
  model["models"][last]["model"] = {{"matching", "l1"}};
  e = error_of(model);
  EXPECT_NE(e.find("cfg.json: " + at + ".model.matching: 'l1' is not one of mean, max, rms"), std::string::npos) << e;
}

TEST(ExperimentConfig, SetFilesAreSetsOfTheStudy) {
  json j = minimal();
  j["sets"] = {{"files", {{{"name", "published_eps4"}, {"path", "shared/epsilon_4.pkl"}},
                          {{"name", "mine"}, {"path", "hyb.json"}}}}};
  j["models"].push_back({{"name", "cn"}, {"kind", "covernet"}, {"set", "published_eps4"}});
  const ExperimentConfig c = parse_experiment_config(j, "cfg.json");
  ASSERT_EQ(c.sets.files.size(), 2u);
  const auto specs = set_specs(c.sets);
  const SetSpec& published = specs[specs.size() - 2];
  EXPECT_EQ(published.name, "published_eps4");
  EXPECT_EQ(published.kind, SetKind::kFixed);
  EXPECT_EQ(published.source, "shared/epsilon_4.pkl");
  EXPECT_EQ(published.file(), "sets/published_eps4.npy");
  EXPECT_EQ(specs.back().kind, SetKind::kDynamic);  // a set JSON: dynamic or hybrid, as the file says
  EXPECT_EQ(specs.back().file(), "sets/mine.json");
  EXPECT_EQ(c.find_model("cn")->training.model.trajectory_set, "sets/published_eps4.npy");
  j["sets"]["files"][1]["name"] = "../up";
  EXPECT_NE(error_of(j).find("cfg.json: sets.files[1].name: '../up' cannot be a file name"), std::string::npos)
      << error_of(j);
  j["sets"]["files"][1] = {{"name", "x"}};
  EXPECT_NE(error_of(j).find("cfg.json: sets.files[1].path: is required"), std::string::npos) << error_of(j);
}

TEST(ExperimentConfig, SpeedConditionedSetsAreBuiltAsConfigured) {
  json j = minimal();
  j["sets"] = {{"speed_epsilons_m", {2, 1.5}},
               {"speed", {{"family", "fixed"}, {"mirror", true}, {"scales", {0.9, 1.1}},
                          {"rotations_deg", {-2, 2}}, {"min_gain", 2}}}};
  j["models"].push_back({{"name", "cn"}, {"kind", "covernet"}, {"set", "speed_eps2"}});
  const ExperimentConfig c = parse_experiment_config(j, "cfg.json");
  EXPECT_EQ(c.sets.speed.family, "fixed");
  EXPECT_TRUE(c.sets.speed.augment.mirror);
  EXPECT_EQ(c.sets.speed.augment.scales, (std::vector<double>{0.9, 1.1}));
  EXPECT_EQ(c.sets.speed.augment.rotations_deg, (std::vector<double>{-2, 2}));
  EXPECT_EQ(c.sets.speed.min_gain, 2u);
  const auto specs = set_specs(c.sets);
  ASSERT_GE(specs.size(), 2u);
  const SetSpec& two = specs[specs.size() - 2];
  EXPECT_EQ(two.name, "speed_eps2");
  EXPECT_TRUE(two.speed_conditioned);
  EXPECT_EQ(two.kind, SetKind::kDynamic);  // state-dependent, a set JSON
  EXPECT_EQ(two.file(), "sets/speed_eps2.json");
  EXPECT_EQ(specs.back().name, "speed_eps1.5");
  EXPECT_FALSE(specs.front().speed_conditioned);
  EXPECT_EQ(c.find_model("cn")->training.model.trajectory_set, "sets/speed_eps2.json");
  EXPECT_EQ(to_json(c.sets).at("speed").at("rotations_deg"), json({-2, 2}));
  // Defaults: none built, fixed bins, no augmentation.
  const ExperimentConfig d = parse_experiment_config(minimal(), "cfg.json");
  EXPECT_TRUE(d.sets.speed_epsilons_m.empty());
  EXPECT_EQ(d.sets.speed.family, "fixed");
  EXPECT_TRUE(d.sets.speed.augment.empty());
  // The library's rules, with the field's path.
  j["sets"]["speed"]["family"] = "joint";
  EXPECT_NE(error_of(j).find("cfg.json: sets.speed.family: 'joint' is not one of fixed, hybrid"), std::string::npos)
      << error_of(j);
  j["sets"]["speed"]["family"] = "hybrid";
  EXPECT_NE(error_of(j).find("sets.speed.min_gain: min_gain = 2: applies to fixed bins only"), std::string::npos)
      << error_of(j);
  j["sets"]["speed"]["min_gain"] = 1;
  j["sets"]["speed"]["refine"] = 3;
  EXPECT_NE(error_of(j).find("sets.speed.refine: refine_iterations = 3: applies to fixed bins only"),
            std::string::npos)
      << error_of(j);
  j["sets"]["speed"]["family"] = "fixed";
  EXPECT_EQ(parse_experiment_config(j, "cfg.json").sets.speed.refine, 3u);
  EXPECT_EQ(to_json(parse_experiment_config(j, "cfg.json").sets).at("speed").at("refine"), 3);
  EXPECT_FALSE(to_json(c.sets).at("speed").contains("refine")) << "off: not in the stage hash";
  j["sets"]["speed"]["refine"] = -1;
  EXPECT_NE(error_of(j).find("sets.speed.refine"), std::string::npos) << error_of(j);
  j["sets"]["speed"]["refine"] = 0;
  j["sets"]["speed"]["family"] = "hybrid";
  j["sets"]["speed"]["scales"] = {1.0};
  EXPECT_NE(error_of(j).find("sets.speed.augment: "), std::string::npos) << error_of(j);
  j["sets"]["speed"]["scales"] = {0.9};
  j["sets"]["speed"]["rotations_deg"] = {"two"};
  EXPECT_NE(error_of(j).find("sets.speed.rotations_deg: expected numbers"), std::string::npos) << error_of(j);
  j["sets"]["speed"].erase("rotations_deg");
  j["sets"]["speed"]["overlap"] = 1;
  EXPECT_NE(error_of(j).find("sets.speed.overlap"), std::string::npos) << error_of(j);  // unknown key
  j["sets"]["speed"].erase("overlap");
  EXPECT_EQ(error_of(j), "");
}

TEST(ExperimentConfig, NullIsRefusedAsInTheTrainingConfig) {
  json j = minimal();
  j["evaluation"] = {{"max_samples", nullptr}};
  EXPECT_NE(error_of(j).find("cfg.json: evaluation.max_samples: is null"), std::string::npos) << error_of(j);
}

TEST(ExperimentConfig, ReadsFilesAndReportsBadJson) {
  EXPECT_THROW(load_experiment_config("/nonexistent/x.json"), InputError);
}

}  // namespace
}  // namespace covernet::experiment
