#include "covernet/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;

TEST(AtomicFile, WritesAndReplaces) {
  const fs::path dir = covernet::testing::temp_dir("atomic");
  const fs::path path = dir / "out.txt";
  write_text_atomic(path, "first");
  write_text_atomic(path, "second");
  EXPECT_EQ(read_file(path), "second");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, AFailedWriteLeavesTheTargetAndNoTemporary) {
  const fs::path dir = covernet::testing::temp_dir("atomic_fail");
  const fs::path path = dir / "out.txt";
  write_text_atomic(path, "good");
  EXPECT_THROW(write_file_atomic(path,
                                 [](std::ostream& out) {
                                   out << "half";
                                   throw std::runtime_error("writer failed");
                                 }),
               std::runtime_error);
  EXPECT_EQ(read_file(path), "good");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, MissingFolderIsAnInputErrorNamingThePath) {
  try {
    write_text_atomic("/nonexistent-covernet-dir/x.npy", "x");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-covernet-dir/x.npy"), std::string::npos);
  }
}

TEST(ReadFile, MissingFileNamesIt) {
  try {
    read_file("/nonexistent-covernet-file");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent-covernet-file: no such file");
  }
}

}  // namespace
}  // namespace covernet::io
