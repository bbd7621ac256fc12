// `covernet predict` and `covernet evaluate` end to end on the shared nuscenes-mini-real
// dataroot, against the devkit's predictions and compute_metrics.

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "../cli/run_cli.hpp"
#include "../support/test_paths.hpp"
#include "devkit_fixtures.hpp"

namespace covernet {
namespace {

std::string dataroot() { return (testing::shared_data() / "nuscenes-mini-real").string(); }

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(testing::shared_data() / "nuscenes-mini-real/v1.0-mini/sample.json")) {
      GTEST_SKIP() << "shared data absent: " << dataroot();
    }
    dir_ = testing::temp_dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override {
    if (!dir_.empty()) std::filesystem::remove_all(dir_);
  }
  testing::CliResult run(const std::string& args) { return testing::run_cli(args + " --quiet", dir_.string()); }

  // `group` "submissions": the devkit on the same submission; "mini_val": the devkit on
  // its own baseline predictions for the split (ours equal them to ~1e-13 m).
  void expect_devkit_metrics(const std::filesystem::path& metrics, const std::string& submission,
                             const std::string& group = "submissions", double tol = 1e-12) {
    const auto ours = testing::read_json(metrics);
    const auto fixture = testing::read_json(testing::eval_fixture("devkit_metrics_scene-0103.json"));
    const auto& dk = fixture.at(group).at(submission);
    EXPECT_EQ(ours.at("n"), dk.at("n"));
    for (const auto& [metric, aggregated] : dk.at("metrics").items()) {
      const auto theirs = aggregated.at("RowMean");
      const auto mine = ours.at("devkit").at(metric).at("RowMean");
      ASSERT_EQ(mine.size(), theirs.size()) << metric;
      for (std::size_t i = 0; i < mine.size(); ++i) {
        EXPECT_NEAR(mine[i].get<double>(), theirs[i].get<double>(), tol) << submission << " " << metric << i;
      }
    }
  }

  std::filesystem::path dir_;
};

TEST_F(EvalCli, PredictEqualsTheDevkitsBaselines) {
  for (const char* model : {"constant_velocity_heading", "physics_oracle"}) {
    const auto out = dir_ / (std::string(model) + ".json");
    const auto r = run("predict --dataroot " + dataroot() + " --version v1.0-mini --split mini_val --model " +
                       model + " --out " + out.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto summary = nlohmann::json::parse(r.last_line());
    EXPECT_EQ(summary.at("n"), 61);  // the official mini_val tokens
    const auto ours = predict::read_submission(out);
    std::map<std::string, const predict::Prediction*> by_token;
    for (const auto& p : ours) by_token[p.token()] = &p;
    const auto refs = testing::reference_predictions();
    for (const auto& ref : refs.at(model)) {
      ASSERT_TRUE(by_token.count(ref.token())) << ref.token();
      const auto& mine = *by_token.at(ref.token());
      ASSERT_EQ(mine.modes.size(), 1u);
      for (std::size_t t = 0; t < 12; ++t) {
        EXPECT_LE((mine.modes[0][t] - ref.modes[0][t]).norm(), 1e-6) << model << " " << ref.token() << " " << t;
      }
    }
  }
}

// --max-agents 10 of mini_val's 61: tokens floor(i * 61 / 10), i = 0..9, of the split's
// order (0, 6, 12, 18, 24, 30, 36, 42, 48, 54), each predicted as in the full run.
TEST_F(EvalCli, MaxAgentsKeepsAnEvenSpreadOfTheSplit) {
  const auto all = dir_ / "all.json", some = dir_ / "some.json";
  const std::string base = "predict --dataroot " + dataroot() + " --split mini_val --model constant_velocity_heading";
  ASSERT_EQ(run(base + " --out " + all.string()).exit_code, 0);
  const auto r = run(base + " --max-agents 10 --out " + some.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.last_line()).at("n"), 10);
  const auto full = predict::read_submission(all), capped = predict::read_submission(some);
  ASSERT_EQ(full.size(), 61u);
  ASSERT_EQ(capped.size(), 10u);
  const std::size_t picked[10] = {0, 6, 12, 18, 24, 30, 36, 42, 48, 54};
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(capped[i].token(), full[picked[i]].token()) << i;
    EXPECT_EQ(capped[i].modes, full[picked[i]].modes) << i;
  }
  const auto bad = run(base + " --max-agents -1 --out " + (dir_ / "bad.json").string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--max-agents -1"), std::string::npos) << bad.err;
}

TEST_F(EvalCli, PredictThenEvaluateMiniValEqualsTheDevkit) {
  // Both mini_val scenes (boston-seaport and singapore-queenstown), OffRoadRate included.
  for (const char* model : {"constant_velocity_heading", "physics_oracle"}) {
    const auto preds = dir_ / "p.json", metrics = dir_ / "m.json";
    auto r = run("predict --dataroot " + dataroot() + " --split mini_val --model " + model + " --out " +
                 preds.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run("evaluate --dataroot " + dataroot() + " --predictions " + preds.string() + " --out " + metrics.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_devkit_metrics(metrics, model, "mini_val", 1e-9);
    EXPECT_EQ(nlohmann::json::parse(r.last_line()).at("n"), 61);
  }
}

// A one-mode baseline has no on-road alternative to its mode: --on-road-first leaves every
// prediction as it was (on_road_first's rule), through the whole CLI and the real maps.
TEST_F(EvalCli, OnRoadFirstLeavesOneModePredictionsAsTheyWere) {
  const auto plain = dir_ / "plain.json", on_road = dir_ / "on_road.json";
  auto r = run("predict --dataroot " + dataroot() + " --split mini_val --model constant_velocity_heading --out " +
               plain.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run("predict --dataroot " + dataroot() + " --split mini_val --model constant_velocity_heading --on-road-first "
          "--out " + on_road.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.last_line()).at("on_road_first"), true);
  const auto a = predict::read_submission(plain), b = predict::read_submission(on_road);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].token(), b[i].token());
    EXPECT_EQ(a[i].modes, b[i].modes);
    EXPECT_EQ(a[i].probabilities, b[i].probabilities);
  }
}

TEST_F(EvalCli, EvaluateEqualsComputeMetrics) {
  const auto metrics = dir_ / "METRICS.json";
  for (const char* model : {"constant_velocity_heading", "physics_oracle"}) {
    const auto r = run("evaluate --dataroot " + dataroot() + " --version v1.0-mini --predictions " +
                       (testing::shared_data() / "reference" / ("predictions_" + std::string(model) +
                                                                 "_scene-0103.json")).string() +
                       " --out " + metrics.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_devkit_metrics(metrics, model);
    const auto j = testing::read_json(metrics);
    for (const char* key : {"minADE_1", "minADE_5", "minADE_10", "minADE_15", "FDE_1", "HitRate_5_2m"}) {
      EXPECT_TRUE(j.at("paper").contains(key)) << key;
    }
  }
  // A submission with several modes, some off the road.
  const auto fixture = testing::read_json(testing::eval_fixture("devkit_metrics_scene-0103.json"));
  const auto refs = testing::reference_predictions();
  const auto offroad = dir_ / "offroad.json";
  predict::write_submission(offroad, testing::synthetic_submission(fixture.at("offroad"), refs, fixture.at("multimode")));
  const auto r = run("evaluate --dataroot " + dataroot() + " --predictions " + offroad.string() + " --out " +
                     metrics.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_devkit_metrics(metrics, "offroad");
}

TEST_F(EvalCli, BadInputsFailWithClearErrors) {
  const auto bad = dir_ / "bad.json";
  io::write_text_atomic(bad, R"([{"instance": "00000000000000000000000000000000", "sample": "11111111111111111111111111111111",
    "prediction": [[[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0],[0,0]]], "probabilities": [1]}])");
  auto r = run("evaluate --dataroot " + dataroot() + " --predictions " + bad.string() + " --out " +
               (dir_ / "m.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find(bad.string() + ": record 0: unknown token"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "m.json"));
  r = run("predict --dataroot " + dataroot() + " --split mini_val --model kalman --out " + (dir_ / "p.json").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("unknown model 'kalman'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace covernet

namespace covernet::eval {
namespace {

// A synthetic world's map is none of the devkit's four: OffRoadRate takes the map's
// extent from its expansion file's canvas_edge, as the devkit's hard-coded extents equal
// the real files' canvas_edge.
TEST(EvalCliSynth, EvaluatesOffRoadOnASyntheticWorld) {
  const auto dir = covernet::testing::temp_dir("eval_synth");
  const std::string world = (dir / "world").string();
  auto run = [&](const std::string& args) { return covernet::testing::run_cli(args, dir.string()); };
  ASSERT_EQ(run("synth --out " + world + " --scenes 3 --seed 5 --quiet").exit_code, 0);
  const auto p = run("predict --dataroot " + world + " --version v1.0-synth --split val --model physics_oracle --out " +
                     (dir / "p.json").string() + " --quiet");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto e = run("evaluate --dataroot " + world + " --version v1.0-synth --predictions " +
                     (dir / "p.json").string() + " --out " + (dir / "m.json").string());
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto m = nlohmann::json::parse(e.last_line());
  const double off_road = m.at("devkit").at("OffRoadRate").at("RowMean").at(0).get<double>();
  EXPECT_GE(off_road, 0.0);
  EXPECT_LT(off_road, 1.0);  // the oracle's modes mostly stay on the synthetic roads
  EXPECT_GT(m.at("n").get<int>(), 0);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::eval
