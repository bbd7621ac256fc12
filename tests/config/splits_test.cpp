#include "covernet/config/splits.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The data block `data` read as a config's "data" object would be.
DerivedSplits read(const json& data) {
  ObjectReader r(data, "cfg.json", "data");
  DerivedSplits out;
  read_derived_splits(r, out);
  r.finish();
  return out;
}

std::string error_of(const json& data) {
  return testing::input_error_of([&] { read(data); }, "(no error)");
}

const json kMini = json::parse(R"({"splits": {
  "mini_select": {"from": "mini_train", "scenes": ["scene-1077", "scene-1094"]},
  "mini_fit": {"from": "mini_train", "except_scenes": ["scene-1077", "scene-1094"]}}})");

TEST(DerivedSplitsConfig, ReadsBothSpellingsAndWritesThemBack) {
  const DerivedSplits s = read(kMini);
  ASSERT_EQ(s.size(), 2u);
  const DerivedSplit* select = data::nuscenes::find_derived_split(s, "mini_select");
  ASSERT_NE(select, nullptr);
  EXPECT_EQ(select->from, "mini_train");
  EXPECT_EQ(select->scenes, (std::vector<std::string>{"scene-1077", "scene-1094"}));
  EXPECT_TRUE(select->except_scenes.empty());
  EXPECT_EQ(select->defined_at, "cfg.json: data.splits.mini_select");
  EXPECT_EQ(data::nuscenes::find_derived_split(s, "mini_fit")->except_scenes.size(), 2u);
  EXPECT_EQ(to_json(s), kMini.at("splits"));
  EXPECT_TRUE(read(json::object()).empty());
}

TEST(DerivedSplitsConfig, MistakesNameTheField) {
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "mini_train"}}}}}}),
            "cfg.json: data.splits.a.scenes: give exactly one of \"scenes\" (the scenes kept) and "
            "\"except_scenes\" (the scenes left out)");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "mini_train"}, {"scenes", {"x"}}, {"except_scenes", {"y"}}}}}}}),
            "cfg.json: data.splits.a.except_scenes: give exactly one of \"scenes\" (the scenes kept) and "
            "\"except_scenes\" (the scenes left out)");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"scenes", {"x"}}}}}}}),
            "cfg.json: data.splits.a.from: is required (the split it is taken from, e.g. mini_train)");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "mini_train"}, {"scenes", json::array()}}}}}}),
            "cfg.json: data.splits.a.scenes: must list at least one scene");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "mini_train"}, {"scenes", {"x", "y", "x"}}}}}}}),
            "cfg.json: data.splits.a.scenes[2]: 'x' is listed twice");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "mini_train"}, {"scenes", {"x"}}, {"sceens", {"y"}}}}}}}),
            "cfg.json: data.splits.a.sceens: unknown field");
  EXPECT_EQ(error_of({{"splits", {{"train_val", {{"from", "train"}, {"scenes", {"x"}}}}}}}),
            "cfg.json: data.splits.train_val: 'train_val' is a split of the challenge already; give the derived "
            "split another name");
  EXPECT_EQ(error_of({{"splits", {{"a", {{"from", "b"}, {"scenes", {"x"}}}}, {"b", {{"from", "val"}, {"scenes", {"x"}}}}}}}),
            "cfg.json: data.splits.a.from: 'b' is itself a derived split; take it from a split of the dataroot");
  EXPECT_EQ(error_of({{"splits", {"a"}}}),
            "cfg.json: data.splits: expected {\"<name>\": {\"from\": \"<split>\", \"scenes\": [...]}}, got [\"a\"]");
}

TEST(SplitRoles, ThePapersProtocolIsDisjoint) {
  // nuScenes: fitted on train, selected on train_val, reported on val (official lists).
  const SceneResolver official = official_scene_resolver({});
  EXPECT_TRUE(split_roles_problem({"train", "train_val", "val"}, official).empty());
  // mini: two of mini_train's scenes held out for selection.
  const DerivedSplits mini = read(kMini);
  EXPECT_TRUE(split_roles_problem({"mini_fit", "mini_select", "mini_val"}, official_scene_resolver(mini)).empty());
}

TEST(SplitRoles, OverlapsAreRefusedNamingTheScenes) {
  const DerivedSplits mini = read(kMini);
  const SceneResolver resolve = official_scene_resolver(mini);
  // Fitted on all of mini_train, selected on two of its scenes.
  SplitProblem p = split_roles_problem({"mini_train", "mini_select", "mini_val"}, resolve);
  EXPECT_EQ(p.field, "select_split");
  EXPECT_EQ(p.what, "'mini_select' shares 2 of its 2 scenes (scene-1077, scene-1094) with train_split 'mini_train'");
  p = split_roles_problem({"train", "train", "val"}, resolve);
  EXPECT_EQ(p.field, "select_split");
  EXPECT_NE(p.what.find("'train' is the train_split too"), std::string::npos) << p.what;
  p = split_roles_problem({"train", "train_val", "train"}, resolve);
  EXPECT_EQ(p.field, "val_split");
  // Selecting on the evaluation split: refused, unless allowed.
  p = split_roles_problem({"mini_fit", "mini_val", "mini_val"}, resolve);
  EXPECT_EQ(p.field, "select_split");
  EXPECT_NE(p.what.find("'mini_val' is the val_split too: the best epoch would be picked on the evaluation split "
                        "(set allow_selection_on_eval_split to true"),
            std::string::npos)
      << p.what;
  EXPECT_TRUE(split_roles_problem({"mini_fit", "mini_val", "mini_val", true}, resolve).empty());
  // A selection split sharing scenes with the evaluation split counts as selecting on it.
  const DerivedSplits part = read(json::parse(R"({"splits": {"half_val": {"from": "mini_val", "scenes": ["scene-0916"]}}})"));
  p = split_roles_problem({"mini_train", "half_val", "mini_val"}, official_scene_resolver(part));
  EXPECT_EQ(p.field, "select_split");
  EXPECT_NE(p.what.find("'half_val' shares 1 of its 1 scenes (scene-0916) with val_split 'mini_val'"), std::string::npos)
      << p.what;
  // No evaluation split (a training alone): only the fitted and the selection split count.
  EXPECT_TRUE(split_roles_problem({"mini_fit", "mini_select", ""}, resolve).empty());
}

TEST(SplitRoles, UnknownScenesOfADerivedSplitAreNamed) {
  const DerivedSplits bad = read(json::parse(R"({"splits": {"sel": {"from": "mini_train", "scenes": ["scene-0103"]}}})"));
  try {
    split_roles_problem({"mini_train", "sel", "mini_val"}, official_scene_resolver(bad));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cfg.json: data.splits.sel.scenes[0]: 'scene-0103' is not a scene of split "
                                         "'mini_train' (scene-0061, "),
              std::string::npos)
        << e.what();
  }
}

TEST(SplitRoles, ADatarootsOwnListsAreCheckedToo) {
  // A dataroot whose splits.json lets "train_val" overlap "train": what only the dataroot knows.
  const fs::path dir = covernet::testing::temp_dir("config_splits");
  fs::create_directories(dir / "maps/prediction");
  std::ofstream(dir / "maps/prediction/splits.json") << R"({"train": ["w1", "w2"], "train_val": ["w2"], "val": ["w3"]})";
  EXPECT_TRUE(split_roles_problem({"train", "train_val", "val"}, official_scene_resolver({})).empty());
  const SplitProblem p = split_roles_problem({"train", "train_val", "val"}, dataroot_scene_resolver(dir, {}));
  EXPECT_EQ(p.field, "select_split");
  EXPECT_EQ(p.what, "'train_val' shares 1 of its 1 scenes (w2) with train_split 'train'");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::config
