// RasterOptions (sizes, validation) and FadeMode's names.

#include "covernet/raster/raster_options.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace {

using covernet::raster::FadeMode;
using covernet::raster::RasterOptions;

TEST(RasterOptions, SizesAndValidation) {
  RasterOptions p;
  EXPECT_EQ(p.rows(), 500);
  EXPECT_EQ(p.cols(), 500);
  EXPECT_EQ(p.validate(), "");
  p.devkit_parity = true;
  EXPECT_EQ(p.validate(), "");
  p.resolution_m_per_px = 0.2;
  EXPECT_EQ(p.rows(), 250);
  EXPECT_EQ(p.validate(), "");
  p = RasterOptions{};
  p.resolution_m_per_px = 0.0;
  EXPECT_NE(p.validate().find("resolution_m"), std::string::npos);
  p = RasterOptions{};
  p.left_m = -1.0;
  EXPECT_NE(p.validate().find("meters_"), std::string::npos);
  p = RasterOptions{};
  p.history_s = std::nan("");
  EXPECT_NE(p.validate().find("history_s"), std::string::npos);
  p = RasterOptions{};
  p.resolution_m_per_px = 1e-4;
  EXPECT_NE(p.validate().find("8192"), std::string::npos);
}

TEST(RasterOptions, SizesTruncateAsPythonInt) {
  RasterOptions p;
  p.resolution_m_per_px = 0.3;  // 50 / 0.3 = 166.67 -> 166
  EXPECT_EQ(p.rows(), 166);
  EXPECT_EQ(p.cols(), 166);
  p.left_m = 0.0;  // 25 / 0.3 = 83.33 -> 83
  EXPECT_EQ(p.cols(), 83);
}

TEST(RasterOptions, DevkitParityNeedsTheDevkitsCropToBeTheRaster) {
  // At 0.3 m/px the devkit's canvas is int(80 / 0.3) = 266 px, its crop columns
  // int(133 - 83.3) = 49 .. int(133 + 83.3) = 216: 167 columns, not the raster's 166.
  RasterOptions p;
  p.resolution_m_per_px = 0.3;
  EXPECT_EQ(p.validate(), "");
  p.devkit_parity = true;
  const std::string why = p.validate();
  EXPECT_NE(why.find("devkit_parity"), std::string::npos) << why;
  EXPECT_NE(why.find("49..216 of 266"), std::string::npos) << why;
}

TEST(FadeMode, NamesParseBothWays) {
  EXPECT_EQ(covernet::raster::parse_fade_mode("value"), FadeMode::kValue);
  EXPECT_EQ(covernet::raster::parse_fade_mode("saturation"), FadeMode::kSaturation);
  EXPECT_EQ(covernet::raster::parse_fade_mode("hue"), std::nullopt);
  EXPECT_EQ(covernet::raster::parse_fade_mode("Value"), std::nullopt);
  EXPECT_EQ(covernet::raster::fade_mode_name(FadeMode::kSaturation), "saturation");
  EXPECT_EQ(covernet::raster::fade_mode_name(FadeMode::kValue), "value");
}

}  // namespace
