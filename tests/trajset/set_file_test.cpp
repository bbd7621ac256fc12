#include "covernet/trajset/set_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::trajset {
namespace {

namespace fs = std::filesystem;

DynamicSet example() {
  DynamicSet set;
  set.hybrid = true;
  set.epsilon_m = 2.0;
  set.model.bicycle.wheelbase_m = 3.1;
  set.model.speed_knots_per_octave = 32;
  set.profiles = {ControlProfile::constant(0.25, -1.5, 6.0)};
  ControlProfile two;
  two.input = SteeringInput::kSteerAngle;
  two.segments = {{2.0, 0.1, 1.0}, {6.0, -0.05, 0.0}};
  set.profiles.push_back(two);
  std::vector<float> xy(2 * 12 * 2);
  for (std::size_t i = 0; i < xy.size(); ++i) xy[i] = 0.1f * static_cast<float>(i) - 1.7f;
  set.fixed = TrajectorySet(2, 12, xy);
  return set;
}

TEST(SetFile, RoundTripsExactly) {
  const fs::path dir = covernet::testing::temp_dir("set_file");
  const DynamicSet set = example();
  write_dynamic_set(dir / "h.json", set);
  const DynamicSet back = read_dynamic_set(dir / "h.json");
  EXPECT_TRUE(back.hybrid);
  EXPECT_EQ(back.epsilon_m, 2.0);
  EXPECT_EQ(back.model.bicycle.wheelbase_m, 3.1);
  EXPECT_EQ(back.model.speed_knots_per_octave, 32);
  EXPECT_EQ(back.model.bicycle.horizon, 12u);
  ASSERT_EQ(back.profiles.size(), 2u);
  EXPECT_EQ(back.profiles[1].input, SteeringInput::kSteerAngle);
  EXPECT_EQ(back.profiles[1].segments[1].steer, -0.05);
  EXPECT_EQ(back.profiles[0].segments[0].accel_mps2, -1.5);
  EXPECT_EQ(back.fixed.values(), set.fixed.values());  // bit for bit
  // ... so the materialised sets are equal too.
  EXPECT_EQ(back.materialise(7.3).values(), set.materialise(7.3).values());
  fs::remove_all(dir);
}

void expect_error(const fs::path& path, const std::string& text, const std::string& fragment) {
  io::write_text_atomic(path, text);
  try {
    read_dynamic_set(path);
    ADD_FAILURE() << "no error for " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(SetFile, MalformedFilesNameTheField) {
  const fs::path dir = covernet::testing::temp_dir("set_file_bad");
  write_dynamic_set(dir / "good.json", example());
  const std::string good = io::read_file(dir / "good.json");
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  const fs::path bad = dir / "bad.json";
  expect_error(bad, "{", "not valid JSON");
  expect_error(bad, "[1]", "document: is not an object");
  expect_error(bad, replaced("\"epsilon_m\":2.0", "\"eps\":2.0"), ": epsilon_m: is missing");
  expect_error(bad, replaced("\"kind\":\"hybrid\"", "\"kind\":\"mixed\""), "kind: 'mixed'");
  expect_error(bad, replaced("\"wheelbase_m\":3.1", "\"wheelbase\":3.1"), "model.wheelbase_m: is missing");
  expect_error(bad, replaced("\"wheelbase_m\":3.1", "\"wheelbase_m\":-3.1"), "wheelbase_m");
  expect_error(bad, replaced("\"until_s\":2.0", "\"until_s\":\"2\""), "profiles[1].segments[0].until_s: is not a number");
  expect_error(bad, replaced("\"horizon\":12", "\"horizon\":11"), "fixed[0]: is not a list of 11 points");
  expect_error(bad, replaced("\"kind\":\"hybrid\"", "\"kind\":\"dynamic\""), "a dynamic set has no fixed part");
  try {
    read_dynamic_set(dir / "missing.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::trajset
