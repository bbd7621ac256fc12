#include "covernet/trajset/set_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/coverage.hpp"

namespace covernet::trajset {
namespace {

namespace fs = std::filesystem;

class SetIoTest : public ::testing::Test {
 protected:
  fs::path dir_ = covernet::testing::temp_dir("set_io");
  void TearDown() override { fs::remove_all(dir_); }
};

void expect_error(const fs::path& path, const std::string& fragment) {
  try {
    read_trajectory_set(path);
    FAIL() << "expected an error containing '" << fragment << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST_F(SetIoTest, NpyRoundTrip) {
  const TrajectorySet set(2, 2, {0.5f, 1, 2, 3, -4, 5, 6, 7.25f});
  write_trajectory_set_npy(dir_ / "s.npy", set);
  const TrajectorySet back = read_trajectory_set(dir_ / "s.npy");
  EXPECT_EQ(back.size(), 2u);
  EXPECT_EQ(back.horizon(), 2u);
  EXPECT_EQ(back.values(), set.values());
}

TEST_F(SetIoTest, ReadsFloat64Npy) {
  io::write_npy(dir_ / "d.npy", {1, 1, 2}, std::vector<double>{0.25, -1.5});
  EXPECT_EQ(read_trajectory_set(dir_ / "d.npy").values(), (std::vector<float>{0.25f, -1.5f}));
}

TEST_F(SetIoTest, RejectsWrongShapesNaNAndUnknownTypes) {
  io::write_npy(dir_ / "shape.npy", {2, 3}, std::vector<float>(6, 0.0f));
  expect_error(dir_ / "shape.npy", "shape (2, 3) is not [K, T, 2]");
  io::write_npy(dir_ / "three.npy", {1, 2, 3}, std::vector<float>(6, 0.0f));
  expect_error(dir_ / "three.npy", "shape (1, 2, 3)");
  io::write_npy(dir_ / "nan.npy", {1, 2, 2}, std::vector<float>{0, 0, 0, NAN});
  expect_error(dir_ / "nan.npy", "trajectory 0, point 1, y is NaN");
  std::ofstream(dir_ / "set.csv") << "1,2\n";
  expect_error(dir_ / "set.csv", "unknown trajectory file type '.csv'");
}

std::string hex_bytes(const std::string& hex) {
  std::string bytes;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    bytes.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return bytes;
}

TEST_F(SetIoTest, RejectsPicklesOfTheWrongStructure) {
  // pickle.dumps([[[1.0, 2.0]], [[1.0, 2.0], [3.0, 4.0]]], protocol=3): ragged.
  std::ofstream(dir_ / "ragged.pkl", std::ios::binary)
      << hex_bytes(
             "80035d7100285d71015d710228473ff000000000000047400000000000000065615d7103285d71"
             "0428473ff0000000000000474000000000000000655d71052847400800000000000047401000000"
             "00000006565652e");
  expect_error(dir_ / "ragged.pkl", "trajectory 1 has 2 points, trajectory 0 has 1");
  // pickle.dumps([[[1.0, 2.0, 3.0]]], protocol=3): three coordinates.
  std::ofstream(dir_ / "xyz.pkl", std::ios::binary)
      << hex_bytes(
             "80035d71005d71015d710228473ff00000000000004740000000000000004740080000000000"
             "006561612e");
  expect_error(dir_ / "xyz.pkl", "trajectory 0, point 0 has 3 coordinates");
}

struct PublishedSet {
  const char* file;
  double epsilon;
  std::size_t size;
};

class PublishedSets : public ::testing::TestWithParam<PublishedSet> {};

TEST_P(PublishedSets, ReadNativelyWithTheirSizesAndCoverThemselves) {
  const std::string rel = std::string("trajsets/") + GetParam().file;
  COVERNET_REQUIRE_SHARED(rel);
  const TrajectorySet set = read_trajectory_set(covernet::testing::shared_data() / rel);
  EXPECT_EQ(set.size(), GetParam().size);
  EXPECT_EQ(set.horizon(), 12u);
  const Nearest nearest = nearest_elements(set, set, Metric::kMax, false);
  EXPECT_EQ(coverage_at(nearest, {GetParam().epsilon}), std::vector<double>{1.0});
  // Agent frame, +y forward: the trajectories move forward on the whole.
  double mean_final_y = 0.0;
  for (std::size_t i = 0; i < set.size(); ++i) mean_final_y += set.trajectory(i)[23];
  EXPECT_GT(mean_final_y / static_cast<double>(set.size()), 5.0);
}

INSTANTIATE_TEST_SUITE_P(Epsilons, PublishedSets,
                         ::testing::Values(PublishedSet{"epsilon_2.pkl", 2.0, 2206},
                                           PublishedSet{"epsilon_4.pkl", 4.0, 415},
                                           PublishedSet{"epsilon_8.pkl", 8.0, 64}));

}  // namespace
}  // namespace covernet::trajset
