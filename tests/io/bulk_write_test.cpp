#include "covernet/io/bulk_write.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;

TEST(BulkWrite, ReplacesWholeFilesAndLeavesNoTemporary) {
  const fs::path dir = covernet::testing::temp_dir("bulk_write");
  const std::vector<std::uint8_t> first = {1, 2, 3}, second = {4, 5};
  write_file_renamed(dir / "a.png", first);
  write_file_renamed(dir / "a.png", second);
  EXPECT_EQ(read_file(dir / "a.png"), std::string("\x04\x05", 2));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  sync_filesystem(dir);
  fs::remove_all(dir);
}

TEST(BulkWrite, ErrorsNameThePath) {
  const fs::path dir = covernet::testing::temp_dir("bulk_write_errors");
  try {
    write_file_renamed(dir / "missing/a.png", std::vector<std::uint8_t>{1});
    FAIL() << "no error for a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/a.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(sync_filesystem(dir / "missing"), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::io
