// `covernet experiment` through the binary: flags, progress on stderr, the JSON summary
// as the last stdout line, errors naming the field.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../cli/run_cli.hpp"
#include "../support/spawn.hpp"
#include "../support/test_paths.hpp"
#include "covernet/experiment/experiment.hpp"
#include "covernet/experiment/learned.hpp"
#include "covernet/io/atomic_file.hpp"
#include "tiny_config.hpp"

namespace covernet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(ExperimentCli, RunsTheStudyAndSkipsItOnARerun) {
  const fs::path d = testing::temp_dir("experiment_cli");
  json config = testing::tiny_experiment_config(false);
  config["evaluation"]["max_samples"] = 10;
  io::write_text_atomic(d / "tiny.json", config.dump(2));
  const std::string args = "experiment --config " + (d / "tiny.json").string() + " --out " + (d / "run").string() +
                           " --only cv,oracle";
  const auto first = testing::run_cli(args, d.string());
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const json summary = json::parse(first.last_line());
  EXPECT_EQ(summary.at("command"), "experiment");
  EXPECT_EQ(summary.at("skipped"), 0);
  EXPECT_EQ(summary.at("rows").size(), 2u);
  EXPECT_TRUE(fs::exists(summary.at("report").get<std::string>()));
  EXPECT_NE(first.err.find("[experiment] report: running"), std::string::npos);

  const auto second = testing::run_cli(args + " --quiet", d.string());
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const json again = json::parse(second.last_line());
  EXPECT_EQ(again.at("ran"), 0);
  EXPECT_EQ(again.at("skipped"), summary.at("ran"));
  EXPECT_EQ(second.err.find("[experiment]"), std::string::npos);  // --quiet
  fs::remove_all(d);
}

TEST(ExperimentCli, BadInputExitsNonZeroNamingTheField) {
  const fs::path d = testing::temp_dir("experiment_cli_bad");
  json config = testing::tiny_experiment_config(false);
  config["sets"]["fixed_epsilons_m"] = {4, 0};
  io::write_text_atomic(d / "bad.json", config.dump());
  const auto r = testing::run_cli("experiment --config " + (d / "bad.json").string() + " --out " + (d / "run").string(),
                                  d.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("sets.fixed_epsilons_m[1]: 0 must be > 0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "run" / "stages"));

  io::write_text_atomic(d / "ok.json", testing::tiny_experiment_config(false).dump());
  const auto only = testing::run_cli(
      "experiment --config " + (d / "ok.json").string() + " --out " + (d / "run").string() + " --only cv,lstm", d.string());
  EXPECT_NE(only.exit_code, 0);
  EXPECT_NE(only.err.find("--only: 'lstm' is not a model"), std::string::npos) << only.err;
  fs::remove_all(d);
}

std::string last_line_of(const fs::path& path) {
  std::istringstream in(io::read_file(path));
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last;
}

// Two real processes, as torchrun would start them on two machines sharing RUN_DIR: rank 0
// runs and records every stage, rank 1 follows its records and joins it in training over
// c10d Gloo; only rank 0 evaluates and writes the report.
TEST(ExperimentCli, TwoRanksShareOneRunDirAndTrainTogether) {
  if (!experiment::learned_models_available()) GTEST_SKIP() << "built without libtorch: no training";
  const fs::path d = testing::temp_dir("experiment_cli_ranks");
  json config = testing::tiny_experiment_config(true);
  config["evaluation"]["max_samples"] = 10;
  io::write_text_atomic(d / "tiny.json", config.dump(2));
  const std::string port = std::to_string(40000 + ::getpid() % 20000);
  std::vector<pid_t> ranks;
  for (int rank = 0; rank < 2; ++rank) {
    const std::vector<std::string> args = {"experiment", "--config", (d / "tiny.json").string(), "--out",
                                           (d / "run").string()};
    ranks.push_back(testing::spawn_process(COVERNET_CLI, args,
                                           {{"RANK", std::to_string(rank)},
                                            {"WORLD_SIZE", "2"},
                                            {"MASTER_ADDR", "127.0.0.1"},
                                            {"MASTER_PORT", port},
                                            {"COVERNET_EXPERIMENT_WAIT_S", "600"}},
                                           d / ("rank" + std::to_string(rank))));
  }
  for (int rank = 0; rank < 2; ++rank) {
    const fs::path stem = d / ("rank" + std::to_string(rank));
    ASSERT_EQ(testing::wait_for_exit(ranks[rank]), 0) << io::read_file(stem.string() + ".err");
  }
  const json r0 = json::parse(last_line_of(d / "rank0.out")), r1 = json::parse(last_line_of(d / "rank1.out"));
  // Rank 0: every model in the table and the report.
  EXPECT_EQ(r0.at("rows").size(), 3u);
  EXPECT_TRUE(fs::exists(r0.at("report").get<std::string>()));
  EXPECT_EQ(r0.at("stages").at("train/covernet_eps8"), "ran");
  // Rank 1: took rank 0's records for the data and set stages, trained, reported nothing.
  EXPECT_FALSE(r1.contains("report"));
  EXPECT_TRUE(r1.at("rows").empty());
  EXPECT_EQ(r1.at("stages").at("train/covernet_eps8"), "ran");
  EXPECT_FALSE(r1.at("stages").contains("report"));
  EXPECT_NE(io::read_file(d / "rank1.err").find("c10d rank 1: training only"), std::string::npos);
  // One training log, written by rank 0, for a world of 2.
  const std::string log = io::read_file(d / "run" / "models" / "covernet_eps8" / "train" / "log.jsonl");
  EXPECT_NE(log.find("\"world_size\":2"), std::string::npos) << log;
  fs::remove_all(d);
}

}  // namespace
}  // namespace covernet
