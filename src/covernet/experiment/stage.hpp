#pragma once
// Resumable stages: each stage of an experiment records its completion in
// RUN_DIR/stages/<stage>.done.json —
//   {"stage": "set/fixed_eps4", "hash": "<16 hex>", "inputs": {...}, "outputs": [paths
//    relative to RUN_DIR], "summary": {...}, "seconds": s}
// — where `hash` is FNV-1a 64 of the canonical JSON of what the stage depends on (its
// config part and the hashes of the stages it reads), so a change anywhere upstream
// reruns it and everything downstream. A stage is skipped when its record exists with
// the same hash and every output it lists exists; otherwise its record is removed
// before it runs (an interrupted stage never looks complete) and written, atomically,
// after. While a stage runs, RUN_DIR/stages/<stage>.started.json holds its hash: a rerun
// with the same hash resumes inside the stage's work folder (training continues from its
// checkpoints), a different hash empties the work folder first.

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace covernet::experiment {

// FNV-1a 64 of `bytes`, as 16 hex digits.
std::string bytes_hash(std::string_view bytes);
// bytes_hash of `j.dump()` (nlohmann::json sorts object keys: canonical).
std::string json_hash(const nlohmann::json& j);

// What a stage body returns.
struct StageOutcome {
  std::vector<std::string> outputs;  // relative to RUN_DIR; all must exist
  nlohmann::json summary = nlohmann::json::object();
};

// A finished stage, as read back from its record.
struct StageResult {
  std::string stage;
  std::string hash;
  bool ran = false;  // false: skipped, complete from an earlier run
  StageOutcome outcome;
  double seconds = 0.0;
};

class StageRunner {
 public:
  // Creates RUN_DIR/stages. `log` prints progress lines (stderr) when enabled.
  StageRunner(std::filesystem::path run_dir, bool show_progress);

  // Runs `body` unless complete (above). `work_dir` (relative to RUN_DIR, may be empty)
  // is the stage's own folder: emptied when the previous attempt had another hash, kept
  // (resumed) when it had the same. Throws whatever body throws, leaving the started
  // marker, so that the next run resumes.
  // A follower (a c10d rank > 0 sharing RUN_DIR with rank 0) writes nothing: it waits for
  // rank 0's record of an ordinary stage, and runs the body of a `collective` stage
  // (training, which all ranks run together) without touching records or work folders.
  const StageResult& run(const std::string& stage, const nlohmann::json& inputs, const std::string& work_dir,
                         const std::function<StageOutcome(bool resume)>& body, bool collective = false);

  // Makes this runner a follower; it waits at most `wait_s` for each of rank 0's records.
  void set_follower(double wait_s) {
    follower_ = true;
    follower_wait_s_ = wait_s;
  }
  bool follower() const { return follower_; }

  // The complete record of `stage` with `hash`, when there is one (outputs present).
  std::optional<StageResult> complete(const std::string& stage, const std::string& hash) const;

  const std::filesystem::path& run_dir() const { return run_dir_; }
  const std::map<std::string, StageResult>& results() const { return results_; }
  void log(const std::string& line) const;

  // RUN_DIR/stages/<stage with '/' as '.'>.done.json
  std::filesystem::path record_path(const std::string& stage) const;
  std::filesystem::path started_path(const std::string& stage) const;

 private:
  std::filesystem::path run_dir_;
  bool show_progress_;
  bool follower_ = false;
  double follower_wait_s_ = 0.0;
  std::map<std::string, StageResult> results_;
};

}  // namespace covernet::experiment
