#include "covernet/data/nuscenes/split.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;

TEST(OfficialSplits, MatchTheDevkitSizes) {
  EXPECT_EQ(official_split_scenes(OfficialSceneList::kTrain).size(), 700u);
  EXPECT_EQ(official_split_scenes(OfficialSceneList::kVal).size(), 150u);
  EXPECT_EQ(official_split_scenes(OfficialSceneList::kTest).size(), 150u);
  EXPECT_EQ(official_split_scenes(OfficialSceneList::kMiniVal),
            (std::vector<std::string>{"scene-0103", "scene-0916"}));
  EXPECT_EQ(official_split_scenes(OfficialSceneList::kMiniTrain).size(), 8u);
  // The challenge's train_val is the first 200 train scenes, train the remaining 500.
  EXPECT_EQ(split_scenes("/nonexistent", "train_val").size(), 200u);
  EXPECT_EQ(split_scenes("/nonexistent", "train").size(), 500u);
  EXPECT_EQ(split_scenes("/nonexistent", "train_val")[0], "scene-0001");
  EXPECT_EQ(split_scenes("/nonexistent", "train")[0], official_split_scenes(OfficialSceneList::kTrain)[200]);
}

TEST(PredictionSplit, MiniSizesEqualTheDevkit) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/maps/prediction/prediction_scenes.json");
  const fs::path root = covernet::testing::shared_data() / "nuscenes-mini-real";
  const PredictionSplit val = load_prediction_split(root, "mini_val");
  EXPECT_EQ(val.tokens.size(), 61u);
  EXPECT_EQ(val.source, "official");
  EXPECT_EQ(load_prediction_split(root, "mini_train").tokens.size(), 838u);
  // scene-0103 comes first in mini_val: its 43 tokens lead.
  EXPECT_EQ(val.scenes[0], "scene-0103");
}

class SplitFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = covernet::testing::temp_dir("data_split");
    fs::create_directories(dir_ / "maps/prediction");
    write("prediction_scenes.json",
          R"({"world-1": [")" + a_ + R"("], "world-2": [")" + b_ + R"(", ")" + a_ + R"("], "scene-0103": [")" + b_ + R"("]})");
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / "maps/prediction" / name) << text;
  }
  std::string error(const std::string& split) {
    try {
      load_prediction_split(dir_, split);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
  std::string a_ = std::string(32, 'a') + "_" + std::string(32, '1');
  std::string b_ = std::string(32, 'b') + "_" + std::string(32, '2');
};

TEST_F(SplitFiles, OwnSplitFileDefinesAndOverridesNames) {
  write("splits.json", R"({"train": ["world-2", "world-9"], "val": ["world-1"], "holdout": []})");
  const PredictionSplit train = load_prediction_split(dir_, "train");
  EXPECT_EQ(train.tokens, (std::vector<std::string>{b_, a_}));  // world-9 is absent: no tokens
  EXPECT_EQ(train.source, (dir_ / "maps/prediction/splits.json").string());
  EXPECT_EQ(load_prediction_split(dir_, "val").tokens, std::vector<std::string>{a_});
  EXPECT_TRUE(load_prediction_split(dir_, "holdout").tokens.empty());
  // Names the file does not define stay official.
  EXPECT_EQ(load_prediction_split(dir_, "mini_val").tokens, std::vector<std::string>{b_});
  const auto names = available_split_names(dir_);
  EXPECT_NE(std::find(names.begin(), names.end(), "holdout"), names.end());
}

TEST_F(SplitFiles, BadInputIsNamed) {
  EXPECT_NE(error("nope").find("split 'nope' is unknown: this dataroot offers mini_train, mini_val, train, train_val, val"),
            std::string::npos);
  write("splits.json", R"({"train": "world-1"})");
  EXPECT_NE(error("train").find("splits.json: split 'train': expected a list of scene names"), std::string::npos);
  write("splits.json", R"({"train": ["world-1"])");
  EXPECT_NE(error("train").find("splits.json: malformed JSON"), std::string::npos);
  write("splits.json", R"({"train": ["world-1"]})");
  write("prediction_scenes.json", R"({"world-1": ["abc_def"]})");
  EXPECT_NE(error("train").find("prediction_scenes.json: scene 'world-1': entry 0 \"abc_def\" is not"),
            std::string::npos);
  fs::remove(dir_ / "maps/prediction/prediction_scenes.json");
  EXPECT_NE(error("train").find("prediction_scenes.json: no such file"), std::string::npos);
}

TEST(OfficialSplits, TrainValIsHeldOutOfTrain) {
  // The devkit's get_prediction_challenge_split: train_val = create_splits_scenes()
  // ["train"][:200], train = ["train"][200:]; together the whole train list, disjoint, so
  // that a model fitted on train can be selected on train_val.
  const auto train = official_prediction_split_scenes("train");
  const auto train_val = official_prediction_split_scenes("train_val");
  ASSERT_TRUE(train && train_val);
  EXPECT_TRUE(shared_scenes(*train, *train_val).empty());
  EXPECT_EQ(train->size() + train_val->size(), official_split_scenes(OfficialSceneList::kTrain).size());
  EXPECT_TRUE(shared_scenes(*train_val, *official_prediction_split_scenes("val")).empty());
  EXPECT_FALSE(official_prediction_split_scenes("holdout"));
}

TEST(SharedScenes, InTheFirstListsOrder) {
  EXPECT_EQ(shared_scenes({"c", "a", "b", "d"}, {"d", "c", "x"}), (std::vector<std::string>{"c", "d"}));
  EXPECT_TRUE(shared_scenes({"a"}, {}).empty());
}

TEST(DerivedSplits, KeepOrDropScenesInTheBaseOrder) {
  const std::vector<std::string> base = {"s1", "s2", "s3", "s4"};
  DerivedSplit keep{"sel", "base", {"s4", "s2"}, {}, "f.json: data.splits.sel"};
  EXPECT_EQ(derive_scenes(keep, base), (std::vector<std::string>{"s2", "s4"}));
  DerivedSplit drop{"fit", "base", {}, {"s4", "s2"}, "f.json: data.splits.fit"};
  EXPECT_EQ(derive_scenes(drop, base), (std::vector<std::string>{"s1", "s3"}));
}

TEST(DerivedSplits, AnUnknownSceneIsNamedWithItsField) {
  const std::vector<std::string> base = {"s1", "s2"};
  DerivedSplit keep{"sel", "mini_train", {"s1", "s9"}, {}, "f.json: data.splits.sel"};
  try {
    derive_scenes(keep, base);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "f.json: data.splits.sel.scenes[1]: 's9' is not a scene of split 'mini_train' (s1, s2)");
  }
  DerivedSplit all{"fit", "mini_train", {}, {"s1", "s2"}, "f.json: data.splits.fit"};
  EXPECT_THROW(
      {
        try {
          derive_scenes(all, base);
        } catch (const InputError& e) {
          EXPECT_EQ(std::string(e.what()), "f.json: data.splits.fit: leaves no scene of split 'mini_train'");
          throw;
        }
      },
      InputError);
}

TEST(DerivedSplits, MiniTrainHeldOutScenesResolveWithoutADataroot) {
  const DerivedSplits derived = {{"mini_select", "mini_train", {"scene-1077", "scene-1094"}, {}, "c: data.splits.mini_select"},
                                 {"mini_fit", "mini_train", {}, {"scene-1077", "scene-1094"}, "c: data.splits.mini_fit"}};
  std::string source;
  EXPECT_EQ(split_scenes("/nonexistent", "mini_select", &source, derived),
            (std::vector<std::string>{"scene-1077", "scene-1094"}));
  EXPECT_EQ(source, "c: data.splits.mini_select (from mini_train, official)");
  EXPECT_EQ(split_scenes("/nonexistent", "mini_fit", nullptr, derived),
            (std::vector<std::string>{"scene-0061", "scene-0553", "scene-0655", "scene-0757", "scene-0796", "scene-1100"}));
  // Names not derived keep the dataroot's rule.
  EXPECT_EQ(split_scenes("/nonexistent", "mini_val", nullptr, derived).size(), 2u);
}

TEST_F(SplitFiles, DerivedSplitsTakeTheirTokensFromTheBaseScenes) {
  write("splits.json", R"({"train": ["world-1", "world-2"], "val": ["scene-0103"]})");
  const DerivedSplits derived = {{"hold", "train", {"world-2"}, {}, "c: data.splits.hold"},
                                 {"again", "hold", {"world-2"}, {}, "c: data.splits.again"},
                                 {"val", "train", {"world-1"}, {}, "c: data.splits.val"}};
  EXPECT_EQ(load_prediction_split(dir_, "hold", derived).tokens, (std::vector<std::string>{b_, a_}));
  try {
    load_prediction_split(dir_, "again", derived);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c: data.splits.again.from: 'hold' is itself a derived split"), std::string::npos)
        << e.what();
  }
  // A derived name the dataroot's splits.json defines too is ambiguous: refused.
  try {
    load_prediction_split(dir_, "val", derived);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c: data.splits.val: 'val' is also a split of"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace covernet::data::nuscenes
