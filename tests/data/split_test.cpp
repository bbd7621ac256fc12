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

}  // namespace
}  // namespace covernet::data::nuscenes
