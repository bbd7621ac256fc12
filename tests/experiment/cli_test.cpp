// `covernet experiment` through the binary: flags, progress on stderr, the JSON summary
// as the last stdout line, errors naming the field.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "../cli/run_cli.hpp"
#include "../support/test_paths.hpp"
#include "covernet/experiment/experiment.hpp"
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

}  // namespace
}  // namespace covernet
