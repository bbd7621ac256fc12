// The `covernet nuscenes` contract: exact spellings, a JSON summary as the last stdout
// line, devkit-equal helper output, futures as .npy, and bad input that exits non-zero
// naming the file and record and writes nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../data/tiny_dataroot.hpp"
#include "../support/test_paths.hpp"
#include "covernet/io/npy.hpp"
#include "run_cli.hpp"

namespace covernet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_cli;
using testing::TinyWorld;

class NuscenesCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = covernet::testing::temp_dir("cli_nuscenes");
    TinyWorld().write(dir_);
    fs::create_directories(dir_ / "maps/prediction");
    // The tiny world's scene is not a nuScenes scene: its own split file names it.
    std::ofstream(dir_ / "maps/prediction/prediction_scenes.json")
        << json{{"scene-a", {TinyWorld::agent(0), TinyWorld::agent(1), TinyWorld::agent(4)}}}.dump();
    std::ofstream(dir_ / "maps/prediction/splits.json") << R"({"train": ["scene-a"], "val": []})";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string tiny() const { return "--dataroot " + dir_.string() + " --version v1.0-tiny --quiet"; }
  testing::CliResult run(const std::string& args) const { return run_cli(args, dir_.string()); }
  fs::path dir_;
};

TEST_F(NuscenesCli, InfoSummarisesTablesAndSplits) {
  const auto r = run("nuscenes info " + tiny());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.last_line());
  EXPECT_EQ(s.at("samples"), 6);
  EXPECT_EQ(s.at("sample_annotations"), 6);
  EXPECT_EQ(s.at("maps"), json({"boston-seaport"}));
  EXPECT_EQ(s.at("split_tokens").at("train"), 3);
  EXPECT_EQ(s.at("split_tokens").at("mini_val"), 0);
}

TEST_F(NuscenesCli, HelperWritesTheDevkitKeysWithNulls) {
  const auto r = run("nuscenes helper " + tiny() + " --split train --out " + path("h.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = json::parse(r.last_line());
  EXPECT_EQ(s.at("tokens"), 3);
  EXPECT_EQ(s.at("null_velocity"), 1);  // agent 0 has no past
  const json h = json::parse(testing::slurp(path("h.json")));
  const json& first = h.at(TinyWorld::agent(0));
  EXPECT_TRUE(first.at("velocity").is_null());
  EXPECT_EQ(first.at("past_2s_agent"), json::array());
  EXPECT_EQ(first.at("future_6s_global").size(), 5u);
  EXPECT_EQ(h.at(TinyWorld::agent(1)).at("velocity"), 10.0);
  EXPECT_EQ(first.size(), 13u);
}

TEST_F(NuscenesCli, FuturesSkipShortTracksAndWriteStates) {
  // No agent of the tiny world has 12 future points: an error, nothing written.
  const auto none = run("nuscenes futures " + tiny() + " --split train --out " + path("f.npy"));
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("has no agent with 12 future points"), std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(path("f.npy")));
}

TEST_F(NuscenesCli, BadInputFailsClearlyAndWritesNothing) {
  const auto unknown = run("nuscenes helper " + tiny() + " --split nope --out " + path("h.json"));
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.err.find("split 'nope' is unknown"), std::string::npos) << unknown.err;
  fs::remove(dir_ / "v1.0-tiny/sample.json");
  const auto missing = run("nuscenes info " + tiny());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("sample.json: missing: table 'sample'"), std::string::npos) << missing.err;
  std::ofstream(path("tokens.json")) << json{TinyWorld::agent(2)}.dump();
  const auto outside = run("nuscenes helper " + tiny() + " --split train --tokens " + path("tokens.json") +
                           " --out " + path("h.json"));
  EXPECT_NE(outside.exit_code, 0);
  EXPECT_NE(outside.err.find("token " + TinyWorld::agent(2) + " is not in split 'train'"), std::string::npos)
      << outside.err;
  EXPECT_FALSE(fs::exists(path("h.json")));
}

TEST(NuscenesCliMini, HelperEqualsTheDevkitAndFuturesHaveTheirShape) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  COVERNET_REQUIRE_SHARED("reference/helper_scene-0103.json");
  const fs::path dir = covernet::testing::temp_dir("cli_nuscenes_mini");
  const std::string root = (covernet::testing::shared_data() / "nuscenes-mini-real").string();
  const std::string reference = (covernet::testing::shared_data() / "reference/helper_scene-0103.json").string();
  const auto r = run_cli("nuscenes helper --dataroot " + root + " --version v1.0-mini --split mini_val --tokens " +
                             reference + " --out " + (dir / "h.json").string(),
                         dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.last_line()).at("tokens"), 43);
  const json ours = json::parse(testing::slurp((dir / "h.json").string()));
  const json ref = json::parse(testing::slurp(reference));
  for (const auto& [token, rec] : ref.items()) {
    for (std::size_t i = 0; i < rec.at("future_6s_agent").size(); ++i) {
      for (int c = 0; c < 2; ++c) {
        EXPECT_NEAR(ours.at(token).at("future_6s_agent")[i][c].get<double>(),
                    rec.at("future_6s_agent")[i][c].get<double>(), 1e-6);
      }
    }
    EXPECT_EQ(ours.at(token).at("acceleration").is_null(), rec.at("acceleration").is_null());
  }
  const auto f = run_cli("nuscenes futures --dataroot " + root + " --version v1.0-mini --split mini_val --out " +
                             (dir / "f.npy").string() + " --states-out " + (dir / "s.npy").string() +
                             " --tokens-out " + (dir / "t.json").string(),
                         dir.string());
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const json s = json::parse(f.last_line());
  const auto futures = io::read_npy_f32(dir / "f.npy");
  const auto states = io::read_npy_f32(dir / "s.npy");
  EXPECT_EQ(futures.shape, (std::vector<std::size_t>{s.at("n").get<std::size_t>(), 12, 2}));
  EXPECT_EQ(states.shape, (std::vector<std::size_t>{s.at("n").get<std::size_t>(), 3}));
  EXPECT_EQ(s.at("n").get<std::size_t>() + s.at("skipped_short").get<std::size_t>(), 61u);
  for (float v : states.values) EXPECT_TRUE(std::isfinite(v));
  // Row i is the agent of token i: its future is the devkit's future of that token.
  const json tokens = json::parse(testing::slurp((dir / "t.json").string()));
  ASSERT_EQ(tokens.size(), s.at("n").get<std::size_t>());
  std::size_t matched = 0;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if (!ref.contains(tokens[i].get<std::string>())) continue;
    const json& expected = ref.at(tokens[i].get<std::string>()).at("future_6s_agent");
    if (expected.size() != 12) continue;
    ++matched;
    for (std::size_t t = 0; t < 12; ++t) {
      for (std::size_t c = 0; c < 2; ++c) {
        EXPECT_NEAR(futures.values[(i * 12 + t) * 2 + c], expected[t][c].get<double>(), 1e-4) << tokens[i];
      }
    }
  }
  EXPECT_GT(matched, 0u) << "no reference token is among the futures: the row order went untested";
  fs::remove_all(dir);
}

// The held-out futures' agents narrow a set to the road at their poses: `trajset coverage
// --on-road-tokens` and `trajset generalization --test-tokens` agree on the same fixed
// cover, and narrowing only removes elements, so it never covers more.
TEST(NuscenesCliMini, SetsNarrowedToTheRoadAtEachAgentsPose) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  const fs::path dir = covernet::testing::temp_dir("cli_on_road_mini");
  const std::string root = (covernet::testing::shared_data() / "nuscenes-mini-real").string();
  const std::string data = " --dataroot " + root + " --version v1.0-mini";
  const auto run = [&](const std::string& args) { return run_cli(args, dir.string()); };
  const auto at = [&](const std::string& name) { return (dir / name).string(); };
  for (const std::string split : {"mini_train", "mini_val"}) {
    const auto f = run("nuscenes futures" + data + " --quiet --split " + split + " --out " + at(split + ".npy") +
                       " --states-out " + at(split + "_s.npy") + " --tokens-out " + at(split + "_t.json"));
    ASSERT_EQ(f.exit_code, 0) << f.err;
  }
  ASSERT_EQ(run("trajset fixed --candidates " + at("mini_train.npy") + " --epsilon 4 --out " + at("fixed4.npy") +
                " --quiet").exit_code,
            0);
  const std::string val = " --trajectories " + at("mini_val.npy") + " --states " + at("mini_val_s.npy");
  const auto c = run("trajset coverage --set " + at("fixed4.npy") + val + " --epsilon 2,4 --on-road-tokens " +
                     at("mini_val_t.json") + " --quiet" + data);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json cs = json::parse(c.last_line());
  const json& road = cs.at("on_road");
  EXPECT_LT(road.at("elements_per_agent").at("mean").get<double>(), cs.at("k").get<double>());
  EXPECT_LE(road.at("elements_per_agent").at("max").get<std::size_t>(), cs.at("k").get<std::size_t>());
  for (std::size_t e = 0; e < 2; ++e) {
    EXPECT_LE(road.at("covered")[e].get<double>(), cs.at("covered")[e].get<double>());
  }
  const auto g = run("trajset generalization --train " + at("mini_train.npy") + " --states " + at("mini_train_s.npy") +
                     " --test " + at("mini_val.npy") + " --test-states " + at("mini_val_s.npy") +
                     " --families fixed --epsilons 4 --at 2,4 --test-tokens " + at("mini_val_t.json") + " --quiet" + data);
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const json row = json::parse(g.last_line()).at("rows")[0];
  EXPECT_EQ(row.at("elements_per_agent"), cs.at("k"));  // the same greedy cover
  EXPECT_DOUBLE_EQ(row.at("on_road").at("elements_per_agent").get<double>(),
                   road.at("elements_per_agent").at("mean").get<double>());
  EXPECT_EQ(row.at("on_road").at("held_out_coverage"), json({{"2", road.at("covered")[0]}, {"4", road.at("covered")[1]}}));
  // Tokens that do not line up with the trajectories are refused, naming the file.
  std::ofstream(dir / "short.json") << R"(["x"])";
  const auto bad = run("trajset coverage --set " + at("fixed4.npy") + val + " --epsilon 2 --on-road-tokens " +
                       at("short.json") + " --quiet" + data);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("short.json: must be a JSON list of one instance_sample token per trajectory"),
            std::string::npos) << bad.err;
  const auto no_root = run("trajset coverage --set " + at("fixed4.npy") + val + " --epsilon 2 --on-road-tokens " +
                           at("mini_val_t.json"));
  EXPECT_NE(no_root.err.find("--on-road-tokens: needs --dataroot"), std::string::npos) << no_root.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet
