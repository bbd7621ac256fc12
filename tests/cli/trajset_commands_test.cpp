// The `covernet trajset` contract: exact spellings, a JSON summary as the last stdout
// line, and bad input that exits non-zero naming the file and writes nothing.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/candidate_sampler.hpp"
#include "covernet/trajset/set_io.hpp"
#include "run_cli.hpp"

namespace covernet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_cli;

class TrajsetCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = covernet::testing::temp_dir("cli_trajset");
    trajset::CandidateSamplerOptions options;
    options.count = 1500;
    options.seed = 3;
    trajset::write_trajectory_set_npy(dir_ / "cand.npy", trajset::sample_candidates(options).futures);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  testing::CliResult run(const std::string& args) const { return run_cli(args, dir_.string()); }
  fs::path dir_;
};

TEST_F(TrajsetCli, FixedWritesTheSetAndSummarises) {
  const auto r = run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 2 --out " +
                     path("set.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary.at("n_candidates"), 1500);
  EXPECT_EQ(summary.at("epsilon"), 2.0);
  EXPECT_GT(summary.at("seconds").get<double>(), 0.0);
  const auto set = trajset::read_trajectory_set(path("set.npy"));
  EXPECT_EQ(summary.at("k").get<std::size_t>(), set.size());

  // Coverage of the candidates by their own cover at its epsilon is total.
  const auto c = run("trajset coverage --set " + path("set.npy") + " --trajectories " +
                     path("cand.npy") + " --epsilon 1,2 --metric max");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json cov = json::parse(c.last_line());
  EXPECT_EQ(cov.at("n"), 1500);
  EXPECT_EQ(cov.at("epsilon"), json({1.0, 2.0}));
  EXPECT_LT(cov.at("covered")[0].get<double>(), 1.0);
  EXPECT_EQ(cov.at("covered")[1].get<double>(), 1.0);

  const auto info = run("trajset info --set " + path("set.npy"));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_EQ(json::parse(info.last_line()).at("k"), summary.at("k"));
  EXPECT_GT(json::parse(info.last_line()).at("closest_pair_max_distance_m").get<double>(), 0.0);

  // The paper's variant picks only uncovered candidates: elements are > epsilon apart.
  const auto paper = run("trajset fixed --candidates " + path("cand.npy") +
                         " --epsilon 2 --uncovered-only --out " + path("paper.npy"));
  ASSERT_EQ(paper.exit_code, 0) << paper.err;
  const auto paper_info = run("trajset info --set " + path("paper.npy"));
  EXPECT_GT(json::parse(paper_info.last_line()).at("closest_pair_max_distance_m").get<double>(), 2.0);
}

TEST_F(TrajsetCli, RandomizedIsReproducible) {
  const std::string base = "trajset fixed --candidates " + path("cand.npy") +
                           " --epsilon 4 --randomized --seed 7 --out ";
  ASSERT_EQ(run(base + path("a.npy")).exit_code, 0);
  ASSERT_EQ(run(base + path("b.npy")).exit_code, 0);
  EXPECT_EQ(testing::slurp(path("a.npy")), testing::slurp(path("b.npy")));
}

TEST_F(TrajsetCli, CurveAndSample) {
  const auto s = run("trajset sample --count 300 --seed 1 --out " + path("f.npy") +
                     " --states-out " + path("s.npy"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(io::read_npy_f32(path("s.npy")).shape, (std::vector<std::size_t>{300, 3}));
  const auto c = run("trajset curve --candidates " + path("f.npy") + " --epsilons 2,4,8 --out " +
                     path("curve.json"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const json curve = json::parse(c.last_line());
  EXPECT_EQ(curve, json::parse(testing::slurp(path("curve.json"))));
  ASSERT_EQ(curve.at("fixed").size(), 3u);
  EXPECT_GT(curve.at("fixed")[0], curve.at("fixed")[2]);
}

void expect_failure(const testing::CliResult& r, const std::string& fragment) {
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
}

TEST_F(TrajsetCli, BadInputFailsClearlyAndWritesNothing) {
  const std::string out = path("never.npy");
  expect_failure(run("trajset fixed --candidates " + path("missing.npy") + " --epsilon 2 --out " + out),
                 path("missing.npy") + ": no such file");
  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 0 --out " + out),
                 "--epsilon");
  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon -1 --out " + out),
                 "--epsilon");

  io::write_npy(path("nan.npy"), {1, 2, 2}, std::vector<float>{0, 0, NAN, 1});
  expect_failure(run("trajset fixed --candidates " + path("nan.npy") + " --epsilon 2 --out " + out),
                 path("nan.npy") + ": trajectory 0, point 1, x is NaN");

  io::write_npy(path("flat.npy"), {4, 6}, std::vector<float>(24, 0.0f));
  expect_failure(run("trajset fixed --candidates " + path("flat.npy") + " --epsilon 2 --out " + out),
                 "shape (4, 6)");

  // A pickle holding a dict: an opcode our reader refuses.
  std::ofstream(path("dict.pkl"), std::ios::binary) << std::string("\x80\x03}q\x00.", 6);
  expect_failure(run("trajset fixed --candidates " + path("dict.pkl") + " --epsilon 2 --out " + out),
                 "unsupported pickle opcode 0x7d");

  expect_failure(run("trajset fixed --candidates " + path("cand.npy") + " --epsilon 2 --out " +
                     path("no/such/dir/set.npy")),
                 "does not exist");
  expect_failure(run("trajset coverage --set " + path("cand.npy") + " --trajectories " +
                     path("cand.npy") + " --epsilon 2 --metric l1"),
                 "--metric");
  EXPECT_FALSE(fs::exists(out));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
  }
}

TEST_F(TrajsetCli, ReadsThePublishedSets) {
  COVERNET_REQUIRE_SHARED("trajsets/epsilon_4.pkl");
  const auto r = run("trajset info --set " + (covernet::testing::shared_data() / "trajsets/epsilon_4.pkl").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json info = json::parse(r.last_line());
  EXPECT_EQ(info.at("k"), 415);
  EXPECT_EQ(info.at("horizon"), 12);
}

}  // namespace
}  // namespace covernet
