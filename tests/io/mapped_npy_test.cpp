#include "covernet/io/mapped_npy.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <numeric>
#include <vector>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;

// What numpy 1.24 writes in front of np.zeros((2, 5, 5, 3), np.uint8) (checked with
// np.save): magic, version 1.0, header length 118 (0x76), the dict, spaces, newline; the
// data starts at byte 128.
std::string numpy_preamble_2x5x5x3_u1() {
  std::string header = "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 5, 5, 3), }";
  header.append(118 - 1 - header.size(), ' ');
  header.push_back('\n');
  return std::string("\x93NUMPY\x01\x00\x76\x00", 10) + header;
}

class MappedNpyTest : public ::testing::Test {
 protected:
  fs::path dir_ = covernet::testing::temp_dir("mapped_npy");
  void TearDown() override { fs::remove_all(dir_); }
  std::size_t files_in_dir() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
};

TEST(NpyPreamble, MatchesNumpyByteForByte) {
  EXPECT_EQ(npy_preamble("|u1", {2, 5, 5, 3}), numpy_preamble_2x5x5x3_u1());
  // mini_train's rasters: 71 characters of dict, still one 128-byte preamble.
  const std::string big = npy_preamble("|u1", {838, 500, 500, 3});
  EXPECT_EQ(big.size(), 128u);
  EXPECT_EQ(big.substr(10, 71), "{'descr': '|u1', 'fortran_order': False, 'shape': (838, 500, 500, 3), }");
  EXPECT_EQ(big.back(), '\n');
  // A 1-d shape keeps numpy's trailing comma; every preamble ends on a 64-byte boundary.
  const std::string one = npy_preamble("<f4", {7});
  EXPECT_NE(one.find("'shape': (7,), }"), std::string::npos);
  EXPECT_EQ(one.size() % 64, 0u);
}

TEST_F(MappedNpyTest, SlicesLandInCOrderAfterTheHeader) {
  const fs::path path = dir_ / "a.npy";
  {
    MappedNpyWriter npy(path, "|u1", 1, {2, 5, 5, 3});
    EXPECT_EQ(npy.header_bytes(), 128u);
    EXPECT_EQ(npy.file_bytes(), 128u + 150u);
    for (std::size_t i = 0; i < 2; ++i) {
      const auto s = i == 0 ? npy.slice(i) : npy.prepared_slice(i);
      ASSERT_EQ(s.size(), 75u);
      std::iota(s.begin(), s.end(), static_cast<std::uint8_t>(100 * i));
    }
    EXPECT_THROW(npy.slice(2), std::out_of_range);
    EXPECT_FALSE(fs::exists(path));  // only the temporary until commit
    npy.commit();
  }
  const std::string bytes = read_file(path);
  ASSERT_EQ(bytes.size(), 278u);
  EXPECT_EQ(bytes.substr(0, 128), numpy_preamble_2x5x5x3_u1());
  EXPECT_EQ(static_cast<unsigned char>(bytes[128]), 0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[128 + 74]), 74);
  EXPECT_EQ(static_cast<unsigned char>(bytes[128 + 75]), 100);
  EXPECT_EQ(static_cast<unsigned char>(bytes[277]), 174);
  EXPECT_EQ(files_in_dir(), 1u);  // no temporary left
}

TEST_F(MappedNpyTest, WrittenSlicesLandWhereMappedOnesDo) {
  // Slices 0 and 2 through the file (pwrite), 1 through the map: one file, in C order.
  const fs::path path = dir_ / "w.npy";
  {
    MappedNpyWriter npy(path, "|u1", 1, {3, 5, 5, 3});
    std::vector<std::uint8_t> bytes(75);
    for (std::size_t i : {0u, 2u}) {
      std::iota(bytes.begin(), bytes.end(), static_cast<std::uint8_t>(80 * i));
      npy.write_slice(i, bytes);
    }
    const auto mapped = npy.prepared_slice(1);
    std::iota(mapped.begin(), mapped.end(), static_cast<std::uint8_t>(80));
    EXPECT_THROW(npy.write_slice(3, bytes), std::out_of_range);
    EXPECT_THROW(npy.write_slice(0, std::span<const std::uint8_t>(bytes).first(74)), std::invalid_argument);
    npy.commit();
    EXPECT_THROW(npy.write_slice(0, bytes), std::logic_error);
  }
  const std::string got = read_file(path);
  ASSERT_EQ(got.size(), 128u + 225u);
  for (std::size_t k = 0; k < 225; ++k) {
    ASSERT_EQ(static_cast<unsigned char>(got[128 + k]), static_cast<unsigned char>(80 * (k / 75) + k % 75)) << k;
  }
}

TEST_F(MappedNpyTest, NothingRemainsWithoutCommit) {
  {
    MappedNpyWriter npy(dir_ / "a.npy", "|u1", 1, {3, 4});
    npy.slice(0)[0] = 1;
  }
  EXPECT_EQ(files_in_dir(), 0u);
}

TEST_F(MappedNpyTest, AnEmptyFirstAxisIsAHeaderOnly) {
  MappedNpyWriter npy(dir_ / "e.npy", "|u1", 1, {0, 500, 500, 3});
  EXPECT_THROW(npy.slice(0), std::out_of_range);
  npy.commit(false);
  EXPECT_EQ(fs::file_size(dir_ / "e.npy"), 128u);
}

TEST_F(MappedNpyTest, ErrorsNameTheFile) {
  try {
    MappedNpyWriter npy(dir_ / "missing/a.npy", "|u1", 1, {1, 2});
    FAIL() << "no error for a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/a.npy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MappedNpyWriter(dir_ / "b.npy", "|u1", 1, {1u << 31, 1u << 31, 1u << 31, 3}), InputError);
  EXPECT_EQ(files_in_dir(), 0u);
}

// numpy itself reads the file through a memory map, with the shape, dtype and values
// written. Skips where /usr/bin/python3 has no numpy.
TEST_F(MappedNpyTest, NumpyLoadsItMemoryMapped) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy not available";
  }
  const fs::path path = dir_ / "r.npy";
  {
    MappedNpyWriter npy(path, "|u1", 1, {3, 4, 2, 3});
    for (std::size_t i = 0; i < 3; ++i) {
      const auto s = npy.slice(i);
      for (std::size_t k = 0; k < s.size(); ++k) s[k] = static_cast<std::uint8_t>(i * 24 + k);
    }
    npy.commit();
  }
  const std::string check =
      "import numpy as np, sys; a = np.load('" + path.string() +
      "', mmap_mode='r'); "
      "sys.exit(0 if isinstance(a, np.memmap) and a.shape == (3, 4, 2, 3) and a.dtype == np.uint8 "
      "and (a.reshape(-1) == np.arange(72)).all() else 1)";
  EXPECT_EQ(std::system(("/usr/bin/python3 -c \"" + check + "\"").c_str()), 0);
}

}  // namespace
}  // namespace covernet::io
