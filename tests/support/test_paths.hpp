#pragma once
// Where tests find the shared real data, and a skip for when it is absent (a user's
// fresh clone has no ../shared).

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>
#include <system_error>
#include <vector>

namespace covernet::testing {

inline std::filesystem::path shared_data() {
  if (const char* env = std::getenv("COVERNET_SHARED_DATA")) return env;
  return COVERNET_SHARED_DATA;
}

// The folders temp_dir made, removed when the test binary exits (a full ctest run left
// ~100 MB in /tmp each time). COVERNET_KEEP_TEST_FILES=1 keeps them for a look after a
// failure. Child processes of the tests exec or _exit, so they never run this.
class TempDirs {
 public:
  static TempDirs& instance() {
    static TempDirs dirs;
    return dirs;
  }
  void add(const std::filesystem::path& dir) {
    std::lock_guard lock(mutex_);
    dirs_.push_back(dir);
  }
  ~TempDirs() {
    if (const char* keep = std::getenv("COVERNET_KEEP_TEST_FILES"); keep != nullptr && *keep != '\0' && *keep != '0') {
      return;
    }
    for (const auto& dir : dirs_) {
      std::error_code ignored;
      std::filesystem::remove_all(dir, ignored);
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};

// A fresh, empty folder for one test's files.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("covernet_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  TempDirs::instance().add(dir);
  return dir;
}

}  // namespace covernet::testing

// Skips the test, saying which file is missing, when shared data is not there.
#define COVERNET_REQUIRE_SHARED(relative)                                                   \
  do {                                                                                      \
    if (!std::filesystem::exists(covernet::testing::shared_data() / (relative))) {          \
      GTEST_SKIP() << "shared data absent: " << (covernet::testing::shared_data() / (relative)) \
                   << " (tests that need ../shared/data skip without it)";                  \
    }                                                                                       \
  } while (0)
