#pragma once
// Where tests find the shared real data, and a skip for when it is absent (a user's
// fresh clone has no ../shared).

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace covernet::testing {

inline std::filesystem::path shared_data() {
  if (const char* env = std::getenv("COVERNET_SHARED_DATA")) return env;
  return COVERNET_SHARED_DATA;
}

// A fresh, empty folder for one test's files.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("covernet_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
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
