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
using covernet::testing::slurp;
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

// --format npy: one rasters.npy in token order with tokens.txt; the same pixels as the
// PNGs of the default format, and the summary's timing keys.
TEST_F(RasterCli, SplitToNpy) {
  const fs::path out = dir_ / "npy";
  const auto r = run_cli(common() + " --split val --out-dir " + out.string() + " --format npy --threads 2 --quiet",
                         dir_.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.last_line());
  EXPECT_EQ(summary["format"], "npy");
  EXPECT_EQ(summary["count"], 3);
  for (const char* key : {"load_seconds", "render_seconds", "write_seconds", "sync_seconds", "seconds"}) {
    ASSERT_TRUE(summary.contains(key)) << key;
    EXPECT_GE(summary[key].get<double>(), 0.0) << key;
  }
  EXPECT_EQ(summary["npy"], (out / "rasters.npy").string());
  const std::string bytes = slurp((out / "rasters.npy").string());
  const std::size_t slice = 500u * 500u * 3u;
  ASSERT_EQ(bytes.size(), 128u + 3u * slice);
  EXPECT_EQ(bytes.substr(10, 69), "{'descr': '|u1', 'fortran_order': False, 'shape': (3, 500, 500, 3), }");
  std::string listed;
  for (int s = 0; s < 3; ++s) {
    const auto expected = library(RasterWorld::agent(s), covernet::raster::FadeMode::kSaturation, false).rgb;
    EXPECT_EQ(bytes.substr(128 + s * slice, slice), std::string(expected.begin(), expected.end())) << s;
    listed += RasterWorld::agent(s) + "\n";
  }
  EXPECT_EQ(slurp((out / "tokens.txt").string()), listed);
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 2);  // no temporaries
}

TEST_F(RasterCli, PngCompressionLevelsGiveThePixels) {
  for (const int level : {0, 1, 6}) {
    const fs::path out = dir_ / (std::to_string(level) + ".png");
    const auto r = run_cli(common() + " --token " + RasterWorld::agent(1) + " --out " + out.string() +
                               " --png-compression " + std::to_string(level) + " --quiet",
                           dir_.string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(json::parse(r.last_line())["png_compression"], level);
    EXPECT_EQ(covernet::raster::read_png(out).rgb,
              library(RasterWorld::agent(1), covernet::raster::FadeMode::kSaturation, false).rgb);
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
  fails_with("--split val --out-dir " + (dir_ / "f").string() + " --format tiff", "--format 'tiff': expected png or npy");
  fails_with("--split val --out-dir " + (dir_ / "f").string() + " --png-compression 10",
             "--png-compression 10: compression level 10 is outside 0..9");
  fails_with("--token " + RasterWorld::agent(0) + " --out " + (dir_ / "x.png").string() + " --png-compression -1",
             "outside 0..9");
  EXPECT_FALSE(fs::exists(dir_ / "f"));  // flags are checked before anything is written
}

}  // namespace
