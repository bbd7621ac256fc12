#include "covernet/train/checkpoint.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/test_paths.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value (zlib crc32 of "123456789").
  EXPECT_EQ(crc32(std::string("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32(std::string()), 0u);
  // Incremental use continues a running CRC.
  const std::string a = "12345", b = "6789";
  const auto first = crc32(a);
  EXPECT_EQ(crc32({reinterpret_cast<const std::uint8_t*>(b.data()), b.size()}, first), 0xCBF43926u);
}

TEST(CheckpointFile, RoundTripsAndKeepsThePreviousFile) {
  const auto dir = covernet::testing::temp_dir("ckpt_roundtrip");
  const fs::path path = dir / "last.pt";
  write_checkpoint_file(path, "first payload", true);
  EXPECT_EQ(read_checkpoint_file(path), "first payload");
  EXPECT_EQ(fs::file_size(path), kCheckpointHeaderBytes + 13);
  EXPECT_FALSE(fs::exists(dir / "last.pt.prev"));
  write_checkpoint_file(path, std::string("second\0payload", 14), true);
  EXPECT_EQ(read_checkpoint_file(path), std::string("second\0payload", 14));
  EXPECT_EQ(read_checkpoint_file(dir / "last.pt.prev"), "first payload");
  EXPECT_FALSE(fs::exists(dir / "last.pt.tmp"));
  // Header fields at their documented offsets.
  const std::string bytes = io::read_file(path);
  EXPECT_EQ(bytes.substr(0, 8), "CVNTCKPT");
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 1);
  EXPECT_EQ(static_cast<unsigned char>(bytes[16]), 14);
}

TEST(CheckpointFile, DetectsTruncationAndCorruption) {
  const auto dir = covernet::testing::temp_dir("ckpt_corrupt");
  const fs::path path = dir / "c.pt";
  const std::string payload(1000, 'x');
  write_checkpoint_file(path, payload, false);
  std::string bytes = io::read_file(path);

  io::write_text_atomic(path, bytes.substr(0, 700));
  EXPECT_NE(error_of([&] { read_checkpoint_file(path); }).find("truncated: payload has 668 bytes"), std::string::npos);
  io::write_text_atomic(path, bytes.substr(0, 10));
  EXPECT_NE(error_of([&] { read_checkpoint_file(path); }).find("truncated: 10 bytes"), std::string::npos);

  std::string flipped = bytes;
  flipped[500] ^= 0x01;
  io::write_text_atomic(path, flipped);
  const std::string crc = error_of([&] { read_checkpoint_file(path); });
  EXPECT_NE(crc.find("CRC-32"), std::string::npos) << crc;
  EXPECT_NE(crc.find(path.string()), std::string::npos) << crc;

  std::string magic = bytes;
  magic[0] = 'X';
  io::write_text_atomic(path, magic);
  EXPECT_NE(error_of([&] { read_checkpoint_file(path); }).find("not a covernet checkpoint"), std::string::npos);
}

TEST(FindCheckpoint, FallsBackToThePreviousWhenTheNewestIsDamaged) {
  const auto dir = covernet::testing::temp_dir("ckpt_find");
  const fs::path path = dir / "last.pt";
  EXPECT_FALSE(find_checkpoint(path).has_value());
  write_checkpoint_file(path, "older", true);
  write_checkpoint_file(path, "newer", true);
  auto found = find_checkpoint(path);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->payload, "newer");
  EXPECT_TRUE(found->rejected.empty());

  // Truncate the newest: the previous one is used and the reason reported.
  const std::string bytes = io::read_file(path);
  io::write_text_atomic(path, bytes.substr(0, bytes.size() - 2));
  found = find_checkpoint(path);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->payload, "older");
  EXPECT_EQ(found->path, dir / "last.pt.prev");
  ASSERT_EQ(found->rejected.size(), 1u);
  EXPECT_NE(found->rejected[0].find("truncated"), std::string::npos);

  // The newest missing (killed between the two renames): the previous one.
  fs::remove(path);
  found = find_checkpoint(path);
  ASSERT_TRUE(found);
  EXPECT_EQ(found->payload, "older");

  // Both damaged: an error naming both.
  io::write_text_atomic(path, "garbage that is long enough to have a header");
  io::write_text_atomic(dir / "last.pt.prev", "");
  const std::string both = error_of([&] { find_checkpoint(path); });
  EXPECT_NE(both.find("no intact checkpoint"), std::string::npos) << both;
  EXPECT_NE(both.find("last.pt.prev"), std::string::npos) << both;
}

TEST(CheckpointFile, AFailedWriteLeavesTheOldFile) {
  const auto dir = covernet::testing::temp_dir("ckpt_fail");
  const fs::path path = dir / "last.pt";
  write_checkpoint_file(path, "kept", true);
  // A full disk: the temporary is /dev/full, where every write fails with ENOSPC.
  fs::create_symlink("/dev/full", dir / "last.pt.tmp");
  const std::string e = error_of([&] { write_checkpoint_file(path, "new", true); });
  EXPECT_NE(e.find("disk full"), std::string::npos) << e;
  EXPECT_EQ(read_checkpoint_file(path), "kept");
  EXPECT_FALSE(fs::exists(dir / "last.pt.prev"));
  EXPECT_FALSE(fs::exists(fs::symlink_status(dir / "last.pt.tmp")));
}

TEST(RunDirLock, RefusesASecondHolderUntilTheFirstIsGone) {
  const auto dir = covernet::testing::temp_dir("ckpt_lock");
  {
    RunDirLock first(dir);
    const std::string e = error_of([&] { RunDirLock second(dir); });
    EXPECT_NE(e.find("another training run (pid " + std::to_string(::getpid()) + ")"), std::string::npos) << e;
  }
  RunDirLock again(dir);  // released with the first
  SUCCEED();
}

}  // namespace
}  // namespace covernet::train
