// Whole training processes (tests/train/train_driver.cpp): SIGKILL at random moments then
// resume, two runs into one RUN_DIR, and 2-process data parallelism over c10d Gloo.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include "covernet/core/random.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/spawn.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;

pid_t spawn(const std::vector<std::string>& args, const std::map<std::string, std::string>& env,
            const fs::path& log_stem) {
  return covernet::testing::spawn_process(COVERNET_TRAIN_DRIVER, args, env, log_stem);
}

int wait_for(pid_t pid) { return covernet::testing::wait_for_exit(pid); }

std::vector<torch::Tensor> load_dump(const fs::path& path) {
  std::vector<torch::Tensor> tensors;
  torch::load(tensors, path.string());
  return tensors;
}

std::string text(const fs::path& path) {
  std::error_code ec;
  return fs::exists(path, ec) ? io::read_file(path) : std::string();
}

// Waits (up to 60 s: a loaded CI machine starts libtorch slowly) until process `pid`
// holds RUN_DIR's lock, or has exited.
bool wait_for_lock(const fs::path& run_dir, pid_t pid) {
  const std::string pid_text = std::to_string(pid) + "\n";
  for (int i = 0; i < 6000; ++i) {
    if (text(run_dir / ".lock") == pid_text) return true;
    siginfo_t info{};
    // Exited already? (WNOWAIT: leave it for wait_for to collect its status.)
    if (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == pid) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(Faults, SigkillAtRandomMomentsThenResumeEndsWithTheSameWeights) {
  const auto dir = covernet::testing::temp_dir("train_sigkill");
  const std::vector<std::string> common = {"--epochs", "3", "--samples", "24", "--every", "1"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  ASSERT_EQ(wait_for(spawn(with({"--out", (dir / "ref").string(), "--dump", (dir / "ref.pt").string()}), {},
                           dir / "ref")),
            0)
      << text(dir / "ref.err");

  // Each attempt resumes the run and is killed a random 50 .. 700 ms after it took the
  // RUN_DIR lock (so the kill lands in training whatever the machine's load; renders are
  // slowed to 20 ms so that the whole run takes over a second).
  Random random(2024);
  int killed = 0;
  for (int attempt = 0; attempt < 5; ++attempt) {
    const std::string stem = "attempt" + std::to_string(attempt);
    const pid_t pid = spawn(with({"--out", (dir / "run").string(), "--resume", "--render-delay-ms", "20"}), {},
                            dir / stem);
    wait_for_lock(dir / "run", pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(random.integer(50, 700)));
    ::kill(pid, SIGKILL);
    const int code = wait_for(pid);
    if (code == -SIGKILL) ++killed;
    else ASSERT_EQ(code, 0) << text(dir / (stem + ".err"));
  }
  EXPECT_GE(killed, 3) << "too few attempts were killed before finishing";
  ASSERT_EQ(wait_for(spawn(with({"--out", (dir / "run").string(), "--resume", "--dump", (dir / "run.pt").string()}),
                           {}, dir / "final")),
            0)
      << text(dir / "final.err");
  const auto ref = load_dump(dir / "ref.pt"), run = load_dump(dir / "run.pt");
  ASSERT_EQ(ref.size(), run.size());
  for (std::size_t i = 0; i < ref.size(); ++i) EXPECT_TRUE(torch::equal(ref[i], run[i])) << "tensor " << i;
  EXPECT_EQ(text(dir / "ref" / "log.jsonl").size() > 0, true);
  // Every epoch logged exactly once despite the kills.
  const std::string log = text(dir / "run" / "log.jsonl");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 3) << log;
}

TEST(Faults, ASecondRunIntoTheSameRunDirIsRefused) {
  const auto dir = covernet::testing::temp_dir("train_lock");
  const fs::path run = dir / "run";
  // A slow run (50 ms per raster) holds the lock for minutes: it is killed below, once the
  // second has been refused. (With 3 epochs it could finish before a second process had
  // started on a loaded machine, and the second then ran: a flaky test.)
  const pid_t first = spawn({"--out", run.string(), "--render-delay-ms", "50", "--epochs", "100"}, {}, dir / "first");
  ASSERT_TRUE(wait_for_lock(run, first)) << "the first run never took the lock: " << text(dir / "first.err");
  const int second = wait_for(spawn({"--out", run.string(), "--resume"}, {}, dir / "second"));
  EXPECT_EQ(second, 1);
  const std::string err = text(dir / "second.err");
  EXPECT_NE(err.find("another training run (pid " + std::to_string(first) + ")"), std::string::npos) << err;
  ::kill(first, SIGKILL);
  wait_for(first);
}

TEST(Distributed, TwoProcessesEndEqualToOneOnTheSameGlobalBatch) {
  const auto dir = covernet::testing::temp_dir("train_ddp");
  const std::vector<std::string> common = {"--epochs", "2", "--samples", "24", "--batch", "4", "--every", "0"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  ASSERT_EQ(wait_for(spawn(with({"--out", (dir / "one").string(), "--dump", (dir / "one.pt").string()}), {},
                           dir / "one")),
            0)
      << text(dir / "one.err");
  const std::string port = std::to_string(20000 + ::getpid() % 20000);
  std::vector<pid_t> ranks;
  for (int rank = 0; rank < 2; ++rank) {
    ranks.push_back(spawn(with({"--out", (dir / "two").string(), "--dump",
                                (dir / ("rank" + std::to_string(rank) + ".pt")).string()}),
                          {{"RANK", std::to_string(rank)},
                           {"WORLD_SIZE", "2"},
                           {"MASTER_ADDR", "127.0.0.1"},
                           {"MASTER_PORT", port}},
                          dir / ("rank" + std::to_string(rank))));
  }
  for (int rank = 0; rank < 2; ++rank) {
    EXPECT_EQ(wait_for(ranks[rank]), 0) << text(dir / ("rank" + std::to_string(rank) + ".err"));
  }
  const auto one = load_dump(dir / "one.pt"), r0 = load_dump(dir / "rank0.pt"), r1 = load_dump(dir / "rank1.pt");
  ASSERT_EQ(one.size(), r0.size());
  ASSERT_EQ(one.size(), r1.size());
  double max_diff = 0.0;
  for (std::size_t i = 0; i < one.size(); ++i) {
    // The ranks apply the same all-reduced gradient: identical weights.
    EXPECT_TRUE(torch::equal(r0[i], r1[i])) << "tensor " << i;
    // Against one process on the global batch: the mean of two half-batch means differs
    // from the full-batch mean only by float32 rounding.
    max_diff = std::max(max_diff, (one[i] - r0[i]).abs().max().item<double>());
    EXPECT_TRUE(torch::allclose(one[i], r0[i], /*rtol=*/1e-4, /*atol=*/1e-6)) << "tensor " << i;
  }
  std::cerr << "2-process vs 1-process: max |weight difference| " << max_diff << "\n";
  // Only rank 0 writes: one log, with world size 2.
  const std::string log = text(dir / "two" / "log.jsonl");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 2);
  EXPECT_NE(log.find("\"world_size\":2"), std::string::npos);
  EXPECT_NE(log.find("\"process_group\":\"gloo\""), std::string::npos);  // a CPU run: Gloo in any build
}

}  // namespace
}  // namespace covernet::train
