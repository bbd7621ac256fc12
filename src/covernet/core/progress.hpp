#pragma once
// A progress line on stderr for long work: "label  done/total  rate/s  ETA", rewritten in
// place when stderr is a terminal and printed every few seconds otherwise (CI logs).
// Cheap to call from a hot loop: it only looks at the clock every `check_every` ticks.

#include <chrono>
#include <cstdint>
#include <string>

namespace covernet {

// The text of one progress line: "label  done/total (p%)  rate/s  elapsed s  ETA e s";
// without a total (0): "label  done  rate/s  elapsed s". No ETA on the final line.
std::string format_progress_line(const std::string& label, std::uint64_t done,
                                 std::uint64_t total, double elapsed_s, bool final_line);

class Progress {
 public:
  // total == 0 means "unknown": the line shows count and rate but no ETA.
  Progress(std::string label, std::uint64_t total, bool enabled = true);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Sets the amount done so far (monotone).
  void update(std::uint64_t done);
  // Prints the final line (once); called by the destructor if not called before.
  void finish();

 private:
  void print(bool final_line);

  std::string label_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
};

}  // namespace covernet
