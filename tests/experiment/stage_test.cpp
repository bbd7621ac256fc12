#include "covernet/experiment/stage.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/test_paths.hpp"

namespace covernet::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(JsonHash, IsFnv1a64OfTheCanonicalDump) {
  // Reference values: FNV-1a 64 of the bytes "{}" and {"a":1,"b":2} (computed in Python).
  EXPECT_EQ(json_hash(json::object()), "9bf65e00c699fdaf");
  EXPECT_EQ(json_hash(json::parse(R"({"b": 2, "a": 1})")), "fb407221a7be2b51");  // keys sorted
  EXPECT_NE(json_hash(json{{"a", 1}}), json_hash(json{{"a", 2}}));
}

void touch(const fs::path& p, const std::string& text = "x") {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

TEST(StageRunner, RunsOnceThenSkipsWhileInputsAndOutputsStand) {
  const fs::path dir = testing::temp_dir("stage_skip");
  int calls = 0;
  auto body = [&](bool) {
    ++calls;
    touch(dir / "out" / "a.txt", std::to_string(calls));
    return StageOutcome{{"out/a.txt"}, {{"calls", calls}}};
  };
  {
    StageRunner runner(dir, false);
    EXPECT_TRUE(runner.run("s/one", {{"p", 1}}, "", body).ran);
    EXPECT_TRUE(fs::exists(dir / "stages" / "s.one.done.json"));
  }
  {
    StageRunner runner(dir, false);  // a new process, as a rerun
    const StageResult& r = runner.run("s/one", {{"p", 1}}, "", body);
    EXPECT_FALSE(r.ran);
    EXPECT_EQ(r.outcome.summary.at("calls"), 1);  // the recorded summary, read back
    EXPECT_EQ(calls, 1);
  }
  {
    StageRunner runner(dir, false);  // another input: reruns
    EXPECT_TRUE(runner.run("s/one", {{"p", 2}}, "", body).ran);
    EXPECT_EQ(calls, 2);
  }
  fs::remove(dir / "out" / "a.txt");  // an output gone: reruns
  {
    StageRunner runner(dir, false);
    EXPECT_TRUE(runner.run("s/one", {{"p", 2}}, "", body).ran);
    EXPECT_EQ(calls, 3);
  }
  fs::remove_all(dir);
}

TEST(StageRunner, AnInterruptedStageResumesInItsWorkFolderAndAChangedOneStartsClean) {
  const fs::path dir = testing::temp_dir("stage_resume");
  {
    StageRunner runner(dir, false);
    EXPECT_THROW(runner.run("train/m", {{"p", 1}}, "work", [&](bool resume) -> StageOutcome {
      EXPECT_FALSE(resume);
      touch(dir / "work" / "checkpoint");
      throw std::runtime_error("killed");
    }),
                 std::runtime_error);
    EXPECT_FALSE(fs::exists(runner.record_path("train/m")));
    EXPECT_TRUE(fs::exists(runner.started_path("train/m")));
  }
  {
    StageRunner runner(dir, false);
    bool resumed = false;
    runner.run("train/m", {{"p", 1}}, "work", [&](bool resume) {
      resumed = resume;
      EXPECT_TRUE(fs::exists(dir / "work" / "checkpoint"));  // kept for the resume
      touch(dir / "work" / "best");
      return StageOutcome{{"work/best"}, {}};
    });
    EXPECT_TRUE(resumed);
    EXPECT_FALSE(fs::exists(runner.started_path("train/m")));
  }
  {
    StageRunner runner(dir, false);  // changed inputs: the work folder is emptied first
    runner.run("train/m", {{"p", 2}}, "work", [&](bool resume) {
      EXPECT_FALSE(resume);
      EXPECT_FALSE(fs::exists(dir / "work" / "checkpoint"));
      touch(dir / "work" / "best");
      return StageOutcome{{"work/best"}, {}};
    });
  }
  fs::remove_all(dir);
}

TEST(StageRunner, ATornRecordIsNotComplete) {
  const fs::path dir = testing::temp_dir("stage_torn");
  StageRunner runner(dir, false);
  fs::create_directories(dir / "stages");
  io::write_text_atomic(runner.record_path("x"), "{\"hash\": ");  // cut short
  int calls = 0;
  runner.run("x", json::object(), "", [&](bool) {
    ++calls;
    return StageOutcome{};
  });
  EXPECT_EQ(calls, 1);
  fs::remove_all(dir);
}

TEST(StageRunner, ABodyThatForgetsAnOutputIsABug) {
  const fs::path dir = testing::temp_dir("stage_missing");
  StageRunner runner(dir, false);
  EXPECT_THROW(runner.run("x", json::object(), "", [](bool) { return StageOutcome{{"never.txt"}, {}}; }),
               std::logic_error);
  EXPECT_FALSE(fs::exists(runner.record_path("x")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::experiment

namespace covernet::experiment {
namespace {

TEST(StageRunner, AFollowerWaitsForRankZerosRecordsAndWritesNothing) {
  const fs::path dir = testing::temp_dir("stage_follower");
  StageRunner follower(dir, false);
  follower.set_follower(0.5);
  int calls = 0;
  auto body = [&](bool) {
    ++calls;
    touch(dir / "a.txt");
    return StageOutcome{{"a.txt"}, {{"by", "body"}}};
  };
  // Nothing recorded by rank 0: it gives up after the wait, naming the record.
  try {
    follower.run("sets", {{"p", 1}}, "", body);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0 did not complete stage sets"), std::string::npos) << e.what();
  }
  EXPECT_EQ(calls, 0);
  // Rank 0 records it: the follower takes rank 0's record without running the body.
  StageRunner leader(dir, false);
  leader.run("sets", {{"p", 1}}, "", body);
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(follower.run("sets", {{"p", 1}}, "", body).ran);
  EXPECT_EQ(calls, 1);
  // A collective stage (training) runs on every rank, recorded only by rank 0.
  EXPECT_TRUE(follower.run("train/m", {{"p", 1}}, "work", body, /*collective=*/true).ran);
  EXPECT_EQ(calls, 2);
  EXPECT_FALSE(fs::exists(follower.record_path("train/m")));
  EXPECT_FALSE(fs::exists(follower.started_path("train/m")));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::experiment
