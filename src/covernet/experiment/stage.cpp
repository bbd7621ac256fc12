#include "covernet/experiment/stage.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <optional>
#include <thread>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::experiment {

namespace fs = std::filesystem;
using nlohmann::json;

std::string json_hash(const json& j) { return bytes_hash(j.dump()); }

std::string bytes_hash(std::string_view text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

namespace {

std::string file_stem_of_stage(const std::string& stage) {
  std::string s = stage;
  for (char& c : s) {
    if (c == '/') c = '.';
  }
  return s;
}

std::optional<json> read_json_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    return json::parse(io::read_file(path));
  } catch (const std::exception&) {
    return std::nullopt;  // a torn or foreign file: treated as absent (the stage reruns)
  }
}

}  // namespace

StageRunner::StageRunner(fs::path run_dir, bool show_progress)
    : run_dir_(std::move(run_dir)), show_progress_(show_progress) {
  fs::create_directories(run_dir_ / "stages");
}

fs::path StageRunner::record_path(const std::string& stage) const {
  return run_dir_ / "stages" / (file_stem_of_stage(stage) + ".done.json");
}

fs::path StageRunner::started_path(const std::string& stage) const {
  return run_dir_ / "stages" / (file_stem_of_stage(stage) + ".started.json");
}

void StageRunner::log(const std::string& line) const {
  if (show_progress_) std::cerr << "[experiment] " << line << "\n" << std::flush;
}

std::optional<StageResult> StageRunner::complete(const std::string& stage, const std::string& hash) const {
  const auto record = read_json_file(record_path(stage));
  if (!record || !record->is_object() || record->value("hash", "") != hash) return std::nullopt;
  StageResult r;
  r.stage = stage;
  r.hash = hash;
  try {
    r.outcome.outputs = record->at("outputs").get<std::vector<std::string>>();
    r.outcome.summary = record->value("summary", json::object());
    r.seconds = record->value("seconds", 0.0);
  } catch (const json::exception&) {
    return std::nullopt;
  }
  for (const std::string& out : r.outcome.outputs) {
    std::error_code ec;
    if (!fs::exists(run_dir_ / out, ec)) return std::nullopt;
  }
  return r;
}

const StageResult& StageRunner::run(const std::string& stage, const json& inputs, const std::string& work_dir,
                                    const std::function<StageOutcome(bool resume)>& body, bool collective) {
  const std::string hash = json_hash(inputs);
  if (auto done = complete(stage, hash)) {
    log(stage + ": complete, skipped");
    return results_[stage] = std::move(*done);
  }
  if (follower_) {
    if (collective) {
      log(stage + ": running with rank 0 (records are rank 0's)");
      StageResult r;
      r.stage = stage;
      r.hash = hash;
      r.ran = true;
      r.outcome = body(true);
      return results_[stage] = std::move(r);
    }
    log(stage + ": waiting for rank 0 to complete it");
    const auto start = std::chrono::steady_clock::now();
    for (;;) {
      if (auto done = complete(stage, hash)) return results_[stage] = std::move(*done);
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() > follower_wait_s_) {
        throw InputError(record_path(stage).string() + ": rank 0 did not complete stage " + stage + " within " +
                         std::to_string(static_cast<long>(follower_wait_s_)) +
                         " s (is RUN_DIR shared with rank 0, and is rank 0 running the same config?)");
      }
      std::this_thread::sleep_for(std::chrono::seconds(2));
    }
  }
  // The hash of the previous attempt: an interrupted one (started marker), else the
  // last complete one (its record).
  std::optional<std::string> previous;
  if (auto started = read_json_file(started_path(stage)); started && started->is_object()) {
    previous = started->value("hash", "");
  } else if (auto record = read_json_file(record_path(stage)); record && record->is_object()) {
    previous = record->value("hash", "");
  }
  std::error_code ec;
  fs::remove(record_path(stage), ec);
  bool resume = false;
  if (!work_dir.empty()) {
    const fs::path dir = run_dir_ / work_dir;
    if (previous && *previous == hash && fs::exists(dir)) {
      resume = true;
      log(stage + ": resuming an interrupted run in " + work_dir);
    } else if (fs::exists(dir)) {
      fs::remove_all(dir);
      if (previous) log(stage + ": inputs changed, " + work_dir + " emptied");
    }
    fs::create_directories(dir);
  }
  io::write_text_atomic(started_path(stage), json{{"stage", stage}, {"hash", hash}}.dump() + "\n");
  log(stage + ": running");
  const auto start = std::chrono::steady_clock::now();
  StageOutcome outcome = body(resume);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const std::string& out : outcome.outputs) {
    if (!fs::exists(run_dir_ / out)) {
      throw std::logic_error("experiment stage " + stage + " did not write its output " + out);
    }
  }
  json record = {{"stage", stage},     {"hash", hash},       {"inputs", inputs},
                 {"outputs", outcome.outputs}, {"summary", outcome.summary}, {"seconds", seconds}};
  io::write_text_atomic(record_path(stage), record.dump(2) + "\n");
  fs::remove(started_path(stage), ec);
  char took[64];
  std::snprintf(took, sizeof took, "%.1f s", seconds);
  log(stage + ": done in " + took);
  StageResult r;
  r.stage = stage;
  r.hash = hash;
  r.ran = true;
  r.outcome = std::move(outcome);
  r.seconds = seconds;
  return results_[stage] = std::move(r);
}

}  // namespace covernet::experiment
