// Seeded mutation tests of the trajectory-set readers (dynamic/hybrid set JSON, and
// [K, T, 2] sets as .npy and pickle through set_io), run in the normal suite and under
// ASan/UBSan by `scripts/test --sanitize-parsers`: every mutation either loads a set
// that materialises to finite trajectories or fails with an InputError naming the file
// and the field, record or byte — never a crash, another exception type, a hang or an
// unbounded allocation. Regressions follow.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../io/mutation_fuzz.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"

namespace covernet::trajset {
namespace {

namespace fs = std::filesystem;
namespace fuzz = covernet::testing::fuzz;

DynamicSet example(bool hybrid) {
  DynamicSet set;
  set.hybrid = hybrid;
  set.epsilon_m = 2.0;
  set.model.bicycle.wheelbase_m = 3.1;
  set.model.speed_knots_per_octave = 4;
  set.profiles = {ControlProfile::constant(0.25, -1.5, 6.0)};
  ControlProfile two;
  two.input = SteeringInput::kSteerAngle;
  two.segments = {{2.0, 0.1, 1.0}, {6.0, -0.05, 0.0}};
  set.profiles.push_back(two);
  if (hybrid) {
    std::vector<float> xy(2 * 12 * 2);
    for (std::size_t i = 0; i < xy.size(); ++i) xy[i] = 0.1f * static_cast<float>(i) - 1.7f;
    set.fixed = TrajectorySet(2, 12, xy);
  }
  return set;
}

std::string hex_bytes(const std::string& hex) {
  std::string bytes;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) bytes.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  return bytes;
}

// `text` with the one occurrence of `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos || text.find(from, at + 1) != std::string::npos) throw std::logic_error("not once: " + from);
  return text.replace(at, from.size(), to);
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

void check_finite(const TrajectorySet& set) {
  for (float v : set.values()) {
    if (!std::isfinite(v)) throw std::logic_error("a non-finite value in a loaded set");
  }
}

TEST(SetFuzz, DynamicSetFileMutationsLoadOrFailCleanly) {
  const fs::path dir = covernet::testing::temp_dir("trajset_fuzz_json");
  write_dynamic_set(dir / "d.json", example(false));
  write_dynamic_set(dir / "h.json", example(true));
  const std::vector<std::string> seeds = {io::read_file(dir / "d.json"), io::read_file(dir / "h.json")};
  const fs::path path = dir / "fuzz.json";
  fuzz::run(seeds, fuzz::scaled(3000), 51,
            {"dynamic_set", path.string(), {"byte ", "document", "format", "version", "kind", "epsilon_m", "model", "profiles", "fixed", "JSON", "a number beyond"}},
            [&](const std::string& in) {
              write_text(path, in);
              const DynamicSet set = read_dynamic_set(path);
              // Materialised where cheap: what loads must give finite trajectories.
              const auto& b = set.model.bicycle;
              if (static_cast<double>(b.horizon) * std::ceil(b.dt_s / b.step_s) * static_cast<double>(set.profiles.size()) <= 2e4) {
                check_finite(set.materialise(7.3));
                check_finite(set.materialise(0.0));
              }
            });
  fs::remove_all(dir);
}

TEST(SetFuzz, SetFileMutationsThroughSetIoLoadOrFailCleanly) {
  const fs::path dir = covernet::testing::temp_dir("trajset_fuzz_io");
  std::vector<float> xy(3 * 4 * 2);
  for (std::size_t i = 0; i < xy.size(); ++i) xy[i] = 0.25f * static_cast<float>(i) - 2.0f;
  write_trajectory_set_npy(dir / "s.npy", TrajectorySet(3, 4, xy));
  // pickle.dumps([[[0.0, 1.0], [2.0, 3.0]], [[4.0, 5.0], [6.0, 7.0]]], protocol=3)
  const std::string pkl = hex_bytes(
      "80035d7100285d7101285d710228470000000000000000473ff0000000000000655d71032847400000000000000047400800000000"
      "000065655d7104285d710528474010000000000000474014000000000000655d71062847401800000000000047401c000000000000"
      "6565652e");
  write_text(dir / "s.pkl", pkl);
  ASSERT_EQ(read_trajectory_set(dir / "s.pkl").size(), 2u);
  for (const auto& [ext, seed] : {std::pair{std::string(".npy"), io::read_file(dir / "s.npy")}, std::pair{std::string(".pkl"), pkl}}) {
    const fs::path path = dir / ("fuzz" + ext);
    fuzz::run({seed}, fuzz::scaled(2500), ext == ".npy" ? 61 : 62,
              {"set_io" + ext, path.string(), {"byte ", "header", "shape", "element", "trajectory", "point", "top level", "data holds", "magic", "dtype", "version", "Fortran", "points in all"}, false},
              [&](const std::string& in) {
                write_text(path, in);
                check_finite(read_trajectory_set(path));
              });
  }
  fs::remove_all(dir);
}

TEST(SetFuzzRegression, PickleRowsSharedThroughTheMemoAreCapped) {
  // Every row one shared list (BINGET): K * T is not bounded by the file's size. A
  // 1.5 MB file of 2^19 rows each sharing one 2^19-point list asked for 2^39 floats.
  // L0 = [] (memo 0); P = [] (memo 1) holding 2^19 times pt = [1.0, 2.0] (memo 2);
  // L0.append(P); L0 += 2^19 - 1 more P. Read row by row, that was 2^39 floats.
  std::string bytes = hex_bytes("80035d71005d7101285d71022847" "3ff0000000000000" "47" "4000000000000000" "65");
  for (int i = 1; i < (1 << 19); ++i) bytes += hex_bytes("6802");
  bytes += hex_bytes("65") + "a(";
  for (int i = 1; i < (1 << 19); ++i) bytes += hex_bytes("6801");
  bytes += "e.";
  const fs::path dir = covernet::testing::temp_dir("trajset_fuzz_alias");
  write_text(dir / "alias.pkl", bytes);
  try {
    read_trajectory_set(dir / "alias.pkl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("alias.pkl: 524288 trajectories of 524288 points: more than 33554432 points in all"),
              std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SetFuzzRegression, AHugeHorizonWithEmptyFixedTrajectoriesDoesNotReserve) {
  // horizon 1e6 and 100 000 empty fixed trajectories reserved 2e11 floats before the
  // first one's length was checked.
  const fs::path dir = covernet::testing::temp_dir("trajset_fuzz_reserve");
  write_dynamic_set(dir / "h.json", example(true));
  std::string text = io::read_file(dir / "h.json");
  std::string fixed = "\"fixed\":[";
  for (int i = 0; i < 100000; ++i) fixed += i ? ",[]" : "[]";
  fixed += "]";
  const auto from = text.find("\"fixed\":"), to = text.find("]]]", from) + 3;
  text.replace(from, to - from, fixed);
  text = replaced(replaced(text, "\"horizon\":12", "\"horizon\":1000000"), "\"dt_s\":0.5", "\"dt_s\":0.05");
  write_text(dir / "h.json", text);
  try {
    read_dynamic_set(dir / "h.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("h.json: fixed[0]: is not a list of 1000000 points"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(SetFuzzRegression, EndlessSimulationsAndHugeNumbersAreRefused) {
  const fs::path dir = covernet::testing::temp_dir("trajset_fuzz_steps");
  write_dynamic_set(dir / "d.json", example(false));
  std::string text = io::read_file(dir / "d.json");
  const std::string slow = replaced(text, "\"step_s\":0.05", "\"step_s\":1e-300");
  write_text(dir / "slow.json", slow);
  try {
    read_dynamic_set(dir / "slow.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slow.json: model: horizon * dt_s / step_s is more than 1e7 sub-steps"),
              std::string::npos) << e.what();
  }
  // A finite but huge acceleration overflowed the simulated speed to inf (found by the
  // fuzz test: the materialised set held NaN).
  write_text(dir / "fast.json", replaced(text, "\"accel_mps2\":1.0", "\"accel_mps2\":1e308"));
  try {
    read_dynamic_set(dir / "fast.json");
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fast.json: profiles[1].segments[0].accel_mps2: "), std::string::npos) << what;
    EXPECT_NE(what.find("is beyond +-100 m/s^2"), std::string::npos) << what;
  }
  const std::string big = replaced(text, "\"epsilon_m\":2.0", "\"epsilon_m\":1e400");
  write_text(dir / "big.json", big);
  try {
    read_dynamic_set(dir / "big.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("big.json: number 1e400 near byte 13 is beyond the range of a double"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::trajset
