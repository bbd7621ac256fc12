#include "covernet/experiment/config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::experiment {
namespace {

using nlohmann::json;

json minimal() {
  return json::parse(R"({"name": "t", "data": {"source": "synth", "scenes": 2, "seed": 3},
                         "models": [{"name": "cv", "kind": "constant_velocity_heading"}]})");
}

// The message of the InputError that parsing `j` throws ("" when it parses).
std::string error_of(const json& j) {
  try {
    parse_experiment_config(j, "cfg.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ExperimentConfig, MinimalHasTheDocumentedDefaults) {
  const ExperimentConfig c = parse_experiment_config(minimal(), "cfg.json");
  EXPECT_EQ(c.name, "t");
  EXPECT_EQ(c.data.source, DataSource::kSynth);
  EXPECT_EQ(c.data.scenes, 2);
  EXPECT_EQ(c.data.seed, 3u);
  EXPECT_EQ(c.data.version, "v1.0-synth");
  EXPECT_EQ(c.data.train_split, "train");
  EXPECT_EQ(c.data.val_split, "val");
  EXPECT_EQ(c.sets.fixed_epsilons_m, (std::vector<double>{2, 4, 8}));
  EXPECT_EQ(c.evaluation.hit_k_max, 15);
  EXPECT_EQ(c.evaluation.top_modes, 25);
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
      {R"({"data": {"sceens": 4}})", "cfg.json: data.sceens: unknown field"},
      {R"({"data": {"source": "nuscenes", "scenes": null, "seed": null}})", "data.version: is required"},
      {R"({"sets": {"fixed_epsilons_m": [2, -1]}})", "sets.fixed_epsilons_m[1]: -1 must be > 0"},
      {R"({"sets": {"fixed_epsilons_m": [2, 2]}})", "sets.fixed_epsilons_m[1]: 2 is listed twice"},
      {R"({"sets": {"fixed_sizes": [0]}})", "sets.fixed_sizes[0]"},
      {R"({"evaluation": {"top_modes": 30}})", "evaluation.top_modes: 30 must be <= 25"},
      {R"({"evaluation": {"hit_k_max": 20, "top_modes": 10}})", "evaluation.hit_k_max: 20 must be <= top_modes"},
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
  for (const char* name : {"demo", "nuscenes-mini", "nuscenes-paper"}) {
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
  }
  const ExperimentConfig paper = load_experiment_config(std::string(COVERNET_SOURCE_DIR) + "/configs/nuscenes-paper.json");
  EXPECT_EQ(paper.data.source, DataSource::kNuScenes);
  EXPECT_EQ(paper.training.model.backbone, config::Backbone::kResNet50);
  EXPECT_DOUBLE_EQ(paper.training.lr, 1e-4);
  EXPECT_EQ(paper.training.batch_size, 64);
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
