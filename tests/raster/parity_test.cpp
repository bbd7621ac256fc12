// Pixel parity with the devkit: the 43 scene-0103 reference rasters
// (../shared/data/reference/rasters/<token>.png, the devkit's InputRepresentation with
// StaticLayerRasterizer, AgentBoxesWithFadedHistory(1 s) and Rasterizer at its defaults)
// against our devkit_parity path in value mode: every pixel identical (docs/raster.md).
// Skips when ../shared is absent.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "image_compare.hpp"
#include "../support/test_paths.hpp"

namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using covernet::raster::FadeMode;
using covernet::raster::Rasterizer;
using covernet::raster::RasterOptions;
using covernet::testing::compare_images;
using covernet::testing::shared_data;

std::vector<fs::path> reference_pngs() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(shared_data() / "reference/rasters")) {
    if (e.path().extension() == ".png") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(RasterParity, DevkitReferencePngsScene0103) {
  COVERNET_REQUIRE_SHARED("reference/rasters");
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  const auto tables = ns::Tables::load(shared_data() / "nuscenes-mini-real", "v1.0-mini");
  RasterOptions params;
  params.fade = FadeMode::kValue;
  params.history_s = 1.0;
  params.devkit_parity = true;
  const Rasterizer rasterizer(tables, params);
  const auto pngs = reference_pngs();
  ASSERT_EQ(pngs.size(), 43u);
  std::vector<double> identical, mad;
  for (const auto& png : pngs) {
    const auto reference = covernet::raster::read_png(png);
    const auto ours = rasterizer.render(png.stem().string());
    const auto c = compare_images(ours, reference);
    if (const char* dump = std::getenv("COVERNET_RASTER_PARITY_DUMP")) {
      covernet::raster::write_png(fs::path(dump) / png.filename(), ours);
    }
    identical.push_back(c.identical_fraction);
    mad.push_back(c.mean_abs_diff);
    if (std::getenv("COVERNET_RASTER_PARITY_VERBOSE")) {
      std::printf("%s identical %.4f%% mad %.4f\n", png.stem().c_str(), 100 * c.identical_fraction, c.mean_abs_diff);
    }
    EXPECT_EQ(c.differing_pixels, 0u) << png.stem() << ": first at row " << c.first_row << ", col " << c.first_col;
  }
  auto stats = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return std::array<double, 3>{v.front(), v[v.size() / 2], v.back()};
  };
  const auto si = stats(identical), sm = stats(mad);
  std::printf("parity over %zu tokens: identical %% min %.4f median %.4f max %.4f; mean |diff| min %.4f median %.4f "
              "max %.4f\n",
              pngs.size(), 100 * si[0], 100 * si[1], 100 * si[2], sm[0], sm[1], sm[2]);
}

// References for configurations the shipped PNGs do not cover, made by running the
// devkit (tests/raster/fixtures/devkit_rasters.py --out tests/raster/fixtures/devkit_<name>,
// see docs/raster.md). They derive from real map data and are not committed: skipped when
// absent. Every pixel must be identical here too.
TEST(RasterParity, GeneratedDevkitFixtures) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  const fs::path fixtures = fs::path(COVERNET_SOURCE_DIR) / "tests/raster/fixtures";
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(fixtures)) {
    if (e.is_directory() && e.path().filename().string().rfind("devkit_", 0) == 0 &&
        fs::exists(e.path() / "index.json")) {
      dirs.push_back(e.path());
    }
  }
  if (dirs.empty()) GTEST_SKIP() << "no generated devkit fixtures in " << fixtures << " (devkit_rasters.py makes them)";
  const auto tables = ns::Tables::load(shared_data() / "nuscenes-mini-real", "v1.0-mini");
  for (const auto& dir : dirs) {
    const auto index = nlohmann::json::parse(covernet::io::read_file(dir / "index.json"));
    RasterOptions params;
    params.fade = FadeMode::kValue;
    params.history_s = index.at("history_s").get<double>();
    params.devkit_parity = true;
    const Rasterizer rasterizer(tables, params);
    std::size_t n = 0, exact = 0;
    for (const auto& token : index.at("tokens")) {
      const auto c = compare_images(rasterizer.render(token.get<std::string>()),
                                    covernet::raster::read_png(dir / (token.get<std::string>() + ".png")));
      EXPECT_EQ(c.differing_pixels, 0u) << dir.filename() << " " << token << ": first at row " << c.first_row
                                        << ", col " << c.first_col;
      ++n;
      exact += c.differing_pixels == 0;
    }
    std::printf("%s (history %.1f s): %zu tokens, %zu pixel-identical\n", dir.filename().c_str(), params.history_s, n,
                exact);
  }
}

// The fast path draws straight into the agent frame (no 800 x 800 canvas, no
// bilinear rotation, lane hues binned): not pixel-exact, but the same picture. Bounds
// measured on the 43 tokens (value fade): min 90.6% of pixels identical, mean |diff| at most 6.1;
// asserted with a margin: >= 88%, <= 8.
TEST(RasterParity, FastPathCloseToDevkit) {
  COVERNET_REQUIRE_SHARED("reference/rasters");
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini");
  const auto tables = ns::Tables::load(shared_data() / "nuscenes-mini-real", "v1.0-mini");
  RasterOptions params;
  params.fade = FadeMode::kValue;
  const Rasterizer rasterizer(tables, params);
  std::vector<double> identical, mad;
  for (const auto& png : reference_pngs()) {
    const auto ours = rasterizer.render(png.stem().string());
    const auto c = compare_images(ours, covernet::raster::read_png(png));
    if (const char* dump = std::getenv("COVERNET_RASTER_FAST_DUMP")) {
      covernet::raster::write_png(fs::path(dump) / png.filename(), ours);
    }
    identical.push_back(c.identical_fraction);
    mad.push_back(c.mean_abs_diff);
    EXPECT_GE(c.identical_fraction, 0.88) << png.stem();
    EXPECT_LE(c.mean_abs_diff, 8.0) << png.stem();
  }
  std::sort(identical.begin(), identical.end());
  std::sort(mad.begin(), mad.end());
  std::printf("fast path vs devkit: identical %% min %.3f median %.3f; mean |diff| median %.3f max %.3f\n",
              100 * identical.front(), 100 * identical[identical.size() / 2], mad[mad.size() / 2], mad.back());
}

}  // namespace
