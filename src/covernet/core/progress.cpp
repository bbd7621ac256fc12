#include "covernet/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace covernet {

namespace {
using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled),
      tty_(isatty(STDERR_FILENO) == 1),
      start_(Clock::now()),
      last_print_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(std::uint64_t done) {
  done_ = done;
  if (!enabled_) return;
  const auto now = Clock::now();
  // A terminal gets 5 updates a second; a log file one line every 5 s.
  const double interval_s = tty_ ? 0.2 : 5.0;
  if (seconds_between(last_print_, now) < interval_s) return;
  last_print_ = now;
  print(false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  // Work that took under half a second needs no progress line at all.
  if (enabled_ && seconds_between(start_, Clock::now()) >= 0.5) print(true);
}

std::string format_progress_line(const std::string& label, std::uint64_t done,
                                 std::uint64_t total, double elapsed_s, bool final_line) {
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  char eta[48] = "";
  if (total > 0 && rate > 0 && !final_line) {
    std::snprintf(eta, sizeof eta, "  ETA %.0f s",
                  static_cast<double>(total - std::min(done, total)) / rate);
  }
  char line[160];
  if (total > 0) {
    std::snprintf(line, sizeof line, "  %llu/%llu (%.0f%%)  %.0f/s  %.1f s%s",
                  static_cast<unsigned long long>(done), static_cast<unsigned long long>(total),
                  100.0 * static_cast<double>(done) / static_cast<double>(total), rate, elapsed_s,
                  eta);
  } else {
    std::snprintf(line, sizeof line, "  %llu  %.0f/s  %.1f s",
                  static_cast<unsigned long long>(done), rate, elapsed_s);
  }
  return label + line;
}

void Progress::print(bool final_line) {
  const std::string line =
      format_progress_line(label_, done_, total_, seconds_between(start_, Clock::now()), final_line);
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

}  // namespace covernet
