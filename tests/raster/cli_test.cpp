// `covernet raster` end to end on the hand-made world: one token, a whole split on two
// threads, and flag errors. The PNGs must equal the library's rasters.

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "../cli/run_cli.hpp"
#include "../support/test_paths.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "raster_world.hpp"

namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using covernet::testing::RasterWorld;
using covernet::testing::run_cli;
using nlohmann::json;

class RasterCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = covernet::testing::temp_dir("raster_cli");
    RasterWorld().write_all(dir_ / "root");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string common() const { return "raster --dataroot " + (dir_ / "root").string() + " --version v1.0-tiny"; }
  covernet::raster::Image library(const std::string& token, covernet::raster::FadeMode fade, bool parity) const {
    const auto tables = ns::Tables::load(dir_ / "root", "v1.0-tiny");
    covernet::raster::RasterOptions p;
    p.fade = fade;
    p.devkit_parity = parity;
    return covernet::raster::Rasterizer(tables, p).render(token);
  }
  fs::path dir_;
};

TEST_F(RasterCli, OneTokenToPng) {
  const fs::path out = dir_ / "one.png";
  const auto r = run_cli(common() + " --token " + RasterWorld::agent(2) + " --out " + out.string() +
                             " --fade value --devkit-parity --quiet",
                         dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary["command"], "raster");
  EXPECT_EQ(summary["count"], 1);
  EXPECT_EQ(summary["fade"], "value");
  EXPECT_EQ(summary["devkit_parity"], true);
  const auto png = covernet::raster::read_png(out);
  EXPECT_EQ(png.rows, 500);
  EXPECT_EQ(png.cols, 500);
  EXPECT_EQ(png.rgb, library(RasterWorld::agent(2), covernet::raster::FadeMode::kValue, true).rgb);
}

TEST_F(RasterCli, SplitOnTwoThreads) {
  const fs::path out = dir_ / "rasters";
  const auto r = run_cli(common() + " --split val --out-dir " + out.string() + " --threads 2", dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary["count"], 3);
  EXPECT_EQ(summary["threads"], 2);
  EXPECT_EQ(summary["fade"], "saturation");  // the paper's fade by default
  EXPECT_GT(summary["rasters_per_second"].get<double>(), 0.0);
  for (int s = 0; s < 3; ++s) {
    const fs::path png = out / (RasterWorld::agent(s) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_EQ(covernet::raster::read_png(png).rgb,
              library(RasterWorld::agent(s), covernet::raster::FadeMode::kSaturation, false).rgb);
  }
}

TEST_F(RasterCli, FlagErrors) {
  auto fails_with = [&](const std::string& args, const std::string& text) {
    const auto r = run_cli(common() + " " + args, dir_.string());
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find(text), std::string::npos) << args << ": " << r.err;
  };
  fails_with("--token " + RasterWorld::agent(0) + " --out " + (dir_ / "x.png").string() + " --fade hue", "--fade");
  fails_with("--token " + RasterWorld::agent(0), "--out");
  fails_with("--split val", "--out-dir");
  fails_with("--split nosuch --out-dir " + (dir_ / "o").string(), "nosuch");
  fails_with("--token " + RasterWorld::agent(0) + " --out " + (dir_ / "x.png").string() + " --history-s -1",
             "history_s");
  fails_with("--token " + RasterWorld::agent(0) + " --out " + (dir_ / "nowhere/x.png").string(), "does not exist");
}

}  // namespace
