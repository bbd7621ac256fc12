// Pretraining and fine-tuning in a study: a model entry's init_from (another entry's
// trained best.pt) and an entry's own training data (a built-in world of its own).

#include <gtest/gtest.h>

#include <set>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/experiment/config.hpp"
#include "covernet/experiment/experiment.hpp"
#include "covernet/io/atomic_file.hpp"
#include "tiny_config.hpp"

namespace covernet::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json study() {
  return json::parse(R"({"name": "t", "data": {"source": "synth", "scenes": 3, "seed": 3},
                         "sets": {"fixed_epsilons_m": [4, 8]},
                         "training": {"model": {"backbone": "tiny"}, "raster": {"resolution_m": 1.0}},
                         "models": [{"name": "cv", "kind": "constant_velocity_heading"},
                                    {"name": "pre", "kind": "covernet", "set": "fixed_eps4",
                                     "data": {"source": "synth", "scenes": 12, "seed": 9}},
                                    {"name": "ft", "kind": "covernet", "set": "fixed_eps4", "init_from": "pre"}]})");
}

std::string error_of(const json& j) {
  return testing::input_error_of([&] { parse_experiment_config(j, "cfg.json"); });
}

TEST(InitFrom, AFineTuneStartsFromTheOtherEntrysBestCheckpoint) {
  const ExperimentConfig c = parse_experiment_config(study(), "cfg.json");
  const ModelEntry& ft = *c.find_model("ft");
  EXPECT_EQ(ft.init_from, "pre");
  EXPECT_EQ(ft.training.init.checkpoint, "models/pre/train/best.pt");  // relative to RUN_DIR until trained
  EXPECT_EQ(ft.training.init.load, config::InitLoad::kAll);
  EXPECT_TRUE(ft.training.init.freeze.empty());
  EXPECT_EQ(to_json(ft).at("init_from"), "pre");
  EXPECT_FALSE(to_json(*c.find_model("pre")).contains("init_from"));  // absent when unused: old hashes stay
  EXPECT_FALSE(c.find_model("pre")->training.init.enabled());

  json j = study();
  j["models"][2]["init_from"] = {{"model", "pre"}, {"load", "backbone"}, {"freeze", "backbone"}, {"head", "error"}};
  const ExperimentConfig c2 = parse_experiment_config(j, "cfg.json");
  const ModelEntry& ft2 = *c2.find_model("ft");
  EXPECT_EQ(ft2.init_from, "pre");
  EXPECT_EQ(ft2.training.init.load, config::InitLoad::kBackbone);
  EXPECT_EQ(ft2.training.init.freeze, std::vector<std::string>{"backbone"});
  EXPECT_EQ(ft2.training.init.head, config::InitHead::kError);
}

TEST(InitFrom, AnEntrysOwnDataIsABuiltInWorldForItsTrainingOnly) {
  const ExperimentConfig c = parse_experiment_config(study(), "cfg.json");
  const ModelEntry& pre = *c.find_model("pre");
  ASSERT_TRUE(pre.data.has_value());
  EXPECT_EQ(pre.data->scenes, 12);
  EXPECT_EQ(pre.data->seed, 9u);
  EXPECT_EQ(pre.training.dataroot, "data/models/pre/world");
  EXPECT_EQ(pre.training.version, "v1.0-synth");
  EXPECT_EQ(pre.training.train_split, "train");
  EXPECT_EQ(pre.training.select_split, "train_val");
  EXPECT_EQ(to_json(pre).at("data").at("scenes"), 12);
  // The study's own trajectory set: the head transfers whole.
  EXPECT_EQ(pre.training.model.trajectory_set, c.find_model("ft")->training.model.trajectory_set);
  EXPECT_FALSE(c.find_model("ft")->data.has_value());
  EXPECT_FALSE(to_json(*c.find_model("ft")).contains("data"));
}

TEST(InitFrom, SeedsFineTuneTheSameSeedsRunElseTheSingleRun) {
  ModelEntry single, seeded;
  seeded.seeds = {0, 1};
  EXPECT_EQ(init_source_run(single, std::uint64_t{1}, 0), std::nullopt);
  EXPECT_EQ(init_source_run(single, std::nullopt, 0), std::nullopt);
  EXPECT_EQ(init_source_run(seeded, std::uint64_t{1}, 0), std::optional<std::uint64_t>(1));
  EXPECT_EQ(init_source_run(seeded, std::nullopt, 0), std::optional<std::uint64_t>(0));  // training.seed's run
  EXPECT_EQ(init_checkpoint_of("pre", std::nullopt), "models/pre/train/best.pt");
  EXPECT_EQ(init_checkpoint_of("pre", std::uint64_t{1}), "models/pre/seed1/train/best.pt");
}

TEST(InitFrom, MistakesNameTheField) {
  struct Case {
    std::function<void(json&)> change;
    std::string expected;
  };
  const Case cases[] = {
      {[](json& j) { j["models"][2]["init_from"] = "nope"; },
       "cfg.json: models[2].init_from: 'nope' is not a model entry of this config (learned entries: pre)"},
      {[](json& j) { j["models"][2]["init_from"] = "cv"; },
       "cfg.json: models[2].init_from: 'cv' is the physics baseline constant_velocity_heading: it has no weights"},
      {[](json& j) { j["models"][2]["init_from"] = "ft"; },
       "cfg.json: models[2].init_from: 'ft' is this entry: a model cannot start from itself"},
      {[](json& j) { j["models"][1]["init_from"] = "ft"; },
       "cfg.json: models[1].init_from: 'ft' starts a cycle: pre -> ft -> pre"},
      {[](json& j) {
         j["models"][2] = {{"name", "ft"}, {"kind", "mtp"}, {"num_modes", 3}, {"init_from", "pre"}};
       },
       "cfg.json: models[2].init_from: 'pre' is of kind covernet, this entry of kind mtp (the whole model needs the same kind"},
      {[](json& j) { j["models"][2]["model"] = {{"backbone", "resnet18"}}; },
       "cfg.json: models[2].init_from: 'pre' has backbone tiny, this entry resnet18 (init needs the same backbone)"},
      {[](json& j) {
         j["models"][1]["training"] = {{"seeds", {0, 1}}};
         j["models"][2]["training"] = {{"seeds", {1, 2}}};
       },
       "cfg.json: models[2].init_from: seed 2 of this entry has no run of 'pre' to start from (its seeds: 0, 1"},
      {[](json& j) { j["models"][2]["init_from"] = {{"load", "all"}}; },
       "cfg.json: models[2].init_from.model: is required: the name of the entry to start from"},
      {[](json& j) { j["models"][2]["init_from"] = {{"model", "pre"}, {"checkpoint", "x.pt"}}; },
       "cfg.json: models[2].init_from.checkpoint: is the other entry's best.pt"},
      {[](json& j) { j["models"][2]["init_from"] = {{"model", "pre"}, {"lod", "all"}}; },
       "cfg.json: models[2].init_from.lod: unknown field"},
      {[](json& j) { j["models"][2]["init_from"] = {{"model", "pre"}, {"load", "half"}}; },
       "cfg.json: models[2].init_from.load: 'half' is not one of all, backbone"},
      {[](json& j) { j["models"][2]["init_from"] = 3; },
       "cfg.json: models[2].init_from: expected an entry's name or {\"model\": name"},
      {[](json& j) { j["models"][0]["init_from"] = "pre"; },
       "cfg.json: models[0].init_from: is not used by the physics baseline constant_velocity_heading"},
      {[](json& j) { j["models"][2]["training"] = {{"init", {{"checkpoint", "x.pt"}}}}; },
       "cfg.json: models[2].training.init: is set by a model entry's init_from"},
      {[](json& j) { j["training"]["init"] = {{"checkpoint", "x.pt"}}; },
       "cfg.json: training.init: is set by a model entry's init_from"},
      {[](json& j) { j["models"][1]["data"] = {{"source", "nuscenes"}, {"version", "v1.0-mini"}}; },
       "cfg.json: models[1].data.source: \"nuscenes\": an entry's own data is a built-in world (\"synth\")"},
      {[](json& j) { j["models"][1]["data"] = {{"source", "synth"}, {"scenes", 2}}; },
       "cfg.json: models[1].data.scenes: 2: a train, a train_val (selection) and a val scene need >= 3"},
      {[](json& j) { j["models"][1]["data"]["sceens"] = 4; }, "cfg.json: models[1].data.sceens: unknown field"},
      {[](json& j) { j["models"][0]["data"] = {{"source", "synth"}}; },
       "cfg.json: models[0].data: is not used by the physics baseline constant_velocity_heading"},
  };
  for (const Case& c : cases) {
    json j = study();
    c.change(j);
    const std::string e = error_of(j);
    EXPECT_EQ(e.rfind(c.expected, 0), 0u) << "expected '" << c.expected << "'\n     got '" << e << "'";
  }
  // Backbone only may come from another kind.
  json j = study();
  j["models"][2] = {{"name", "ft"}, {"kind", "mtp"}, {"num_modes", 3},
                    {"init_from", {{"model", "pre"}, {"load", "backbone"}}}};
  EXPECT_EQ(error_of(j), "");
}

// The tiny study's CoverNet pretrained on a world of its own, then fine-tuned on the
// study's data from the pretrained best.pt.
TEST(InitFrom, TheFineTuneStageGetsThePretrainedCheckpointAndRerunsWhenItChanges) {
  if (!built_with_training()) GTEST_SKIP() << "this build has no libtorch: no learned model to fine-tune";
  json j = testing::tiny_experiment_config(true);
  json pre = j["models"][2];  // covernet_eps8
  pre["name"] = "pre";
  pre["data"] = {{"source", "synth"}, {"scenes", 3}, {"seed", 5}};
  json ft = j["models"][2];
  ft["name"] = "ft";
  ft["init_from"] = "pre";
  j["models"] = json::array({j["models"][0], pre, ft});
  j["evaluation"]["examples"] = 0;
  const fs::path d = testing::temp_dir("experiment_init_from");
  ExperimentOptions o;
  o.run_dir = d;
  o.show_progress = false;
  o.only = {"ft", "cv"};  // pre is not selected: ft needs it, so it trains first
  const json first = run_experiment(parse_experiment_config(j, "tiny.json"), o).summary;
  for (const char* stage : {"data/pre", "train/pre", "train/ft", "eval/ft"}) {
    EXPECT_EQ(first.at("stages").at(stage), "ran") << stage;
  }
  EXPECT_FALSE(first.at("stages").contains("eval/pre"));
  const fs::path root = fs::absolute(d);
  const json ft_config = json::parse(io::read_file(d / "models/ft/train_config.json"));
  EXPECT_EQ(ft_config.at("init").at("checkpoint"), (root / "models/pre/train/best.pt").string());
  EXPECT_EQ(ft_config.at("data").at("dataroot"), (root / "data/world").string());  // the study's data
  const json pre_config = json::parse(io::read_file(d / "models/pre/train_config.json"));
  EXPECT_EQ(pre_config.at("data").at("dataroot"), (root / "data/models/pre/world").string());
  EXPECT_EQ(pre_config.at("model").at("trajectory_set"), ft_config.at("model").at("trajectory_set"));
  EXPECT_TRUE(fs::exists(d / "data/models/pre/world/v1.0-synth/sample_annotation.json"));
  const json init = json::parse(io::read_file(d / "models/ft/train/init.json"));
  EXPECT_EQ(init.at("checkpoint"), (root / "models/pre/train/best.pt").string());
  EXPECT_TRUE(init.at("reinitialised").empty());  // the same set: the head transfers whole
  const json record = json::parse(io::read_file(d / "stages/train.ft.done.json"));
  EXPECT_EQ(record.at("inputs").at("init_from").at("model"), "pre");
  EXPECT_NE(record.at("inputs").at("init_from").at("checkpoint"), "");

  // A rerun skips everything; a retrained pretrain (another epoch count) reruns the fine-tune.
  const json again = run_experiment(parse_experiment_config(j, "tiny.json"), o).summary;
  EXPECT_EQ(again.at("ran"), 0) << again.at("stages").dump();
  j["models"][1]["training"] = {{"epochs", 2}};
  const json changed = run_experiment(parse_experiment_config(j, "tiny.json"), o).summary;
  EXPECT_EQ(changed.at("stages").at("data/pre"), "skipped");  // the world is generated once
  EXPECT_EQ(changed.at("stages").at("train/pre"), "ran");
  EXPECT_EQ(changed.at("stages").at("train/ft"), "ran");
  EXPECT_EQ(changed.at("stages").at("eval/ft"), "ran");
  EXPECT_EQ(changed.at("stages").at("eval/cv"), "skipped");
  fs::remove_all(d);
}

}  // namespace
}  // namespace covernet::experiment
