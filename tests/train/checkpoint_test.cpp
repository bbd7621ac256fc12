#include "covernet/train/checkpoint.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <torch/torch.h>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "../support/test_paths.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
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

// A zip of one stored entry, built by hand from APPNOTE 6.3: local header, data, central
// directory header, end record. crc32("hello") = 0x3610a686.
std::string one_entry_zip(const std::string& name, const std::string& data, std::uint32_t crc, int method = 0) {
  auto le = [](std::uint64_t v, int bytes) {
    std::string s;
    for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
    return s;
  };
  const auto size = data.size();
  std::string local = le(0x04034b50, 4) + le(20, 2) + le(0, 2) + le(method, 2) + le(0, 4) + le(crc, 4) + le(size, 4) +
                      le(size, 4) + le(name.size(), 2) + le(0, 2) + name;
  std::string central = le(0x02014b50, 4) + le(20, 2) + le(20, 2) + le(0, 2) + le(method, 2) + le(0, 4) + le(crc, 4) +
                        le(size, 4) + le(size, 4) + le(name.size(), 2) + le(0, 2) + le(0, 2) + le(0, 2) + le(0, 2) +
                        le(0, 4) + le(0, 4) + name;
  const std::string body = local + data;
  const std::string end = le(0x06054b50, 4) + le(0, 2) + le(0, 2) + le(1, 2) + le(1, 2) + le(central.size(), 4) +
                          le(body.size(), 4) + le(0, 2);
  return body + central + end;
}

TEST(ZipArchive, ChecksEveryStoredEntryAgainstItsCrc) {
  EXPECT_EQ(zip_archive_problem(one_entry_zip("a.txt", "hello", 0x3610a686u)), "");
  const std::string wrong = zip_archive_problem(one_entry_zip("a.txt", "hellp", 0x3610a686u));
  EXPECT_NE(wrong.find("zip entry 'a.txt': data CRC-32"), std::string::npos) << wrong;
  EXPECT_NE(wrong.find("differs from the directory's 0x3610a686"), std::string::npos) << wrong;
  // Method 8 (deflate, as libtorch writes its code files): "hello" is no deflate stream.
  EXPECT_NE(zip_archive_problem(one_entry_zip("a.txt", "hello", 0x3610a686u, 8)).find("'a.txt': deflate data damaged"),
            std::string::npos);
  EXPECT_NE(zip_archive_problem(one_entry_zip("a.txt", "hello", 0x3610a686u, 12)).find("compression method 12"),
            std::string::npos);
  EXPECT_NE(zip_archive_problem("not a zip archive, just some text").find("no zip end-of-central-directory"),
            std::string::npos);
  EXPECT_NE(zip_archive_problem("PK").find("shorter than a zip end record"), std::string::npos);
  // The end record names a directory beyond the archive once the data is cut away.
  const std::string zip = one_entry_zip("a.txt", "hello", 0x3610a686u);
  EXPECT_NE(zip_archive_problem(zip.substr(10)), "");
}

TEST(ZipArchive, AcceptsLibtorchArchivesAndCatchesAChangedTensorByte) {
  torch::serialize::OutputArchive archive;
  archive.write("weights", torch::arange(64, torch::kFloat32) + 1000.0f);
  std::ostringstream out;
  archive.save_to(out);
  std::string bytes = out.str();
  // (Its code files are deflated, the tensors and pickles stored: both kinds pass.)
  EXPECT_EQ(zip_archive_problem(bytes), "");
  // The tensor's bytes are stored as they are: find 1000.0f and change it.
  const float value = 1000.0f;
  const auto at = bytes.find(std::string(reinterpret_cast<const char*>(&value), sizeof value));
  ASSERT_NE(at, std::string::npos);
  bytes[at] ^= 1;
  const std::string problem = zip_archive_problem(bytes);
  EXPECT_NE(problem.find("data CRC-32"), std::string::npos) << problem;
  EXPECT_NE(problem.find("/data/0'"), std::string::npos) << problem;  // the tensor's record
}

TEST(CheckpointFile, RoundTripsAndKeepsThePreviousFile) {
  const auto dir = covernet::testing::temp_dir("ckpt_roundtrip");
  const fs::path path = dir / "last.pt";
  write_checkpoint_file(path, "first payload", {.keep_previous = true});
  EXPECT_EQ(read_checkpoint_file(path), "first payload");
  EXPECT_EQ(fs::file_size(path), kCheckpointHeaderBytes + 13);
  EXPECT_FALSE(fs::exists(dir / "last.pt.prev"));
  write_checkpoint_file(path, std::string("second\0payload", 14), {.keep_previous = true});
  EXPECT_EQ(read_checkpoint_file(path), std::string("second\0payload", 14));
  EXPECT_EQ(read_checkpoint_file(dir / "last.pt.prev"), "first payload");
  EXPECT_FALSE(fs::exists(dir / "last.pt.tmp"));
  // Header fields at their documented offsets.
  const std::string bytes = io::read_file(path);
  EXPECT_EQ(bytes.substr(0, 8), "CVNTCKPT");
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 1);
  EXPECT_EQ(static_cast<unsigned char>(bytes[16]), 14);
}

// The fingerprint is the header's CRC-32 and size: crc32("123456789") = 0xCBF43926 (the
// check value of CRC-32/IEEE), little-endian, then 9 as a little-endian uint64.
TEST(CheckpointFile, FingerprintIsTheHeadersCrcAndSize) {
  const auto dir = covernet::testing::temp_dir("ckpt_fingerprint");
  const fs::path path = dir / "best.pt";
  EXPECT_EQ(checkpoint_fingerprint(path), "");  // missing
  write_checkpoint_file(path, "123456789");
  EXPECT_EQ(checkpoint_fingerprint(path), std::string("\x26\x39\xF4\xCB\x09\0\0\0\0\0\0\0", 12));
  write_checkpoint_file(path, "123456780");  // same size, another CRC
  EXPECT_NE(checkpoint_fingerprint(path), std::string("\x26\x39\xF4\xCB\x09\0\0\0\0\0\0\0", 12));
  io::write_text_atomic(path, "CVNTCKPT but short");  // 18 bytes: no CRC and size to read
  EXPECT_EQ(checkpoint_fingerprint(path), "");
  io::write_text_atomic(path, std::string(40, 'x'));  // long enough, not a checkpoint
  EXPECT_EQ(checkpoint_fingerprint(path), "");
}

TEST(CheckpointFile, DetectsTruncationAndCorruption) {
  const auto dir = covernet::testing::temp_dir("ckpt_corrupt");
  const fs::path path = dir / "c.pt";
  const std::string payload(1000, 'x');
  write_checkpoint_file(path, payload, {.keep_previous = false});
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
  write_checkpoint_file(path, "older", {.keep_previous = true});
  write_checkpoint_file(path, "newer", {.keep_previous = true});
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
  write_checkpoint_file(path, "kept", {.keep_previous = true});
  // A full disk: the temporary is /dev/full, where every write fails with ENOSPC.
  fs::create_symlink("/dev/full", dir / "last.pt.tmp");
  const std::string e = error_of([&] { write_checkpoint_file(path, "new", {.keep_previous = true}); });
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
