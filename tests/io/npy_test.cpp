#include "covernet/io/npy.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;

// What numpy 1.24 writes for np.save(f, np.arange(6, dtype=np.float32).reshape(2, 3)):
// a 118-byte header padded with spaces so that the data starts at byte 128.
std::string numpy_header_2x3_f4() {
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
  header.append(118 - 1 - header.size(), ' ');
  header.push_back('\n');
  return std::string("\x93NUMPY\x01\x00", 8) + std::string("\x76\x00", 2) + header;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string floats_as_bytes(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

class NpyTest : public ::testing::Test {
 protected:
  fs::path dir_ = covernet::testing::temp_dir("npy");
  void TearDown() override { fs::remove_all(dir_); }
};

TEST_F(NpyTest, ReadsWhatNumpyWrites) {
  const fs::path path = dir_ / "a.npy";
  write_bytes(path, numpy_header_2x3_f4() + floats_as_bytes({0, 1, 2, 3, 4, 5}));
  const NpyArray<float> a = read_npy_f32(path);
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.values, (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(a.stored_dtype, NpyDtype::kFloat32);
}

TEST_F(NpyTest, WritesWhatNumpyWrites) {
  const fs::path path = dir_ / "b.npy";
  write_npy(path, {2, 3}, std::vector<float>{0, 1, 2, 3, 4, 5});
  EXPECT_EQ(read_file(path), numpy_header_2x3_f4() + floats_as_bytes({0, 1, 2, 3, 4, 5}));
}

TEST_F(NpyTest, RoundTripsFloat64AndConvertsToFloat32) {
  const fs::path path = dir_ / "c.npy";
  const std::vector<double> values = {0.1, -2.5, 1e-300, 3.0};
  write_npy(path, {4}, values);
  const NpyArray<double> d = read_npy_f64(path);
  EXPECT_EQ(d.shape, (std::vector<std::size_t>{4}));
  EXPECT_EQ(d.values, values);
  EXPECT_EQ(d.stored_dtype, NpyDtype::kFloat64);
  const NpyArray<float> f = read_npy_f32(path);
  EXPECT_EQ(f.values[0], 0.1f);
  EXPECT_EQ(f.values[1], -2.5f);
}

TEST_F(NpyTest, RoundTripsScalarAndEmptyShapes) {
  write_npy(dir_ / "s.npy", {}, std::vector<float>{7.0f});
  EXPECT_EQ(read_npy_f32(dir_ / "s.npy").values, std::vector<float>{7.0f});
  write_npy(dir_ / "e.npy", {0, 12, 2}, std::vector<float>{});
  EXPECT_EQ(read_npy_f32(dir_ / "e.npy").shape, (std::vector<std::size_t>{0, 12, 2}));
}

void expect_error(const fs::path& path, const std::string& fragment) {
  try {
    read_npy_f32(path);
    FAIL() << "expected an InputError containing '" << fragment << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST_F(NpyTest, RejectsOtherDtypesOrdersAndTruncation) {
  std::string header = numpy_header_2x3_f4();
  const std::string data = floats_as_bytes({0, 1, 2, 3, 4, 5});

  std::string i4 = header;
  i4.replace(i4.find("<f4"), 3, "<i4");
  write_bytes(dir_ / "i4.npy", i4 + data);
  expect_error(dir_ / "i4.npy", "dtype '<i4'");

  std::string be = header;
  be.replace(be.find("<f4"), 3, ">f4");
  write_bytes(dir_ / "be.npy", be + data);
  expect_error(dir_ / "be.npy", "dtype '>f4'");

  std::string fortran = header;
  fortran.replace(fortran.find("False"), 5, "True ");
  write_bytes(dir_ / "f.npy", fortran + data);
  expect_error(dir_ / "f.npy", "Fortran");

  write_bytes(dir_ / "t.npy", header + data.substr(0, 20));
  expect_error(dir_ / "t.npy", "data holds 20 bytes");

  write_bytes(dir_ / "m.npy", "PK\x03\x04 this is a zip");
  expect_error(dir_ / "m.npy", "bad magic");

  expect_error(dir_ / "missing.npy", "no such file");
}

TEST_F(NpyTest, RejectsFloat64OutsideFloat32Range) {
  write_npy(dir_ / "big.npy", {1}, std::vector<double>{1e300});
  expect_error(dir_ / "big.npy", "does not fit in float32");
}

TEST(NpyShape, SpellsShapesAsNumpy) {
  EXPECT_EQ(shape_string({}), "()");
  EXPECT_EQ(shape_string({5}), "(5,)");
  EXPECT_EQ(shape_string({3, 12, 2}), "(3, 12, 2)");
}

}  // namespace
}  // namespace covernet::io
