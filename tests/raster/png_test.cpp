// covernet's PNG encoder: every compression level decodes (with OpenCV's libpng, which
// checks every CRC and the Adler-32) to the pixels encoded, on images that exercise the
// run encoder's cases; the run encoder's zlib stream inflates (zlib) to its input.

#include "covernet/raster/png.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <random>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/raster/detail/run_deflate.hpp"

namespace covernet::raster {
namespace {

namespace fs = std::filesystem;

// Flat regions (long runs up and left), a noisy band (literals), a stripe with a 3-byte
// period (runs against the pixel to the left only) and a last row unlike the one above.
Image test_image(int rows, int cols) {
  Image im;
  im.rows = rows;
  im.cols = cols;
  im.rgb.assign(static_cast<std::size_t>(rows) * cols * 3, 255);
  std::mt19937 rng(7);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      std::uint8_t* px = &im.rgb[(static_cast<std::size_t>(r) * cols + c) * 3];
      if (r > rows / 3 && r < rows / 2) {
        for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(rng());
      } else if (c > cols / 2) {
        px[0] = static_cast<std::uint8_t>(r);
        px[1] = 119;
        px[2] = 153;
      }
    }
  }
  im.rgb[im.rgb.size() - 1] = 0;
  return im;
}

TEST(Png, EveryLevelRoundTrips) {
  const fs::path dir = covernet::testing::temp_dir("png");
  for (const auto& [rows, cols] : {std::pair{1, 1}, std::pair{2, 3}, std::pair{60, 90}, std::pair{500, 500}}) {
    const Image im = test_image(rows, cols);
    for (int level = 0; level <= 9; ++level) {
      const fs::path path = dir / (std::to_string(level) + ".png");
      write_png(path, im, level);
      const Image back = read_png(path);
      ASSERT_EQ(back.rows, rows);
      ASSERT_EQ(back.cols, cols);
      EXPECT_EQ(back.rgb, im.rgb) << rows << " x " << cols << " at level " << level;
    }
  }
  fs::remove_all(dir);
}

TEST(Png, HeaderAndChunksAreAsTheStandardSays) {
  std::vector<std::uint8_t> bytes;
  encode_png(test_image(2, 3), kDefaultPngCompression, bytes);
  ASSERT_GT(bytes.size(), 8u + 25u + 12u + 12u);
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "\x89PNG\r\n\x1a\n");
  // IHDR: length 13, width 3, height 2, 8-bit RGB, no interlace.
  const std::vector<std::uint8_t> ihdr = {0, 0, 0, 13, 'I', 'H', 'D', 'R', 0, 0, 0, 3, 0, 0, 0, 2, 8, 2, 0, 0, 0};
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.begin() + 8, bytes.begin() + 29), ihdr);
  // The file ends with IEND and its fixed CRC AE 42 60 82.
  const std::vector<std::uint8_t> iend = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  EXPECT_EQ(std::vector<std::uint8_t>(bytes.end() - 12, bytes.end()), iend);
}

TEST(Png, BadLevelsAreRefused) {
  EXPECT_EQ(png_compression_problem(0), "");
  EXPECT_EQ(png_compression_problem(9), "");
  EXPECT_NE(png_compression_problem(10).find("outside 0..9"), std::string::npos);
  EXPECT_NE(png_compression_problem(-1).find("outside 0..9"), std::string::npos);
  std::vector<std::uint8_t> out;
  EXPECT_THROW(encode_png(test_image(2, 2), 10, out), std::invalid_argument);
  Image wrong = test_image(2, 2);
  wrong.rgb.pop_back();
  EXPECT_THROW(encode_png(wrong, 1, out), std::invalid_argument);
}

std::vector<std::uint8_t> inflate_all(const std::vector<std::uint8_t>& z, std::size_t size) {
  std::vector<std::uint8_t> out(size + 1);
  uLongf n = static_cast<uLongf>(out.size());
  EXPECT_EQ(::uncompress(out.data(), &n, z.data(), static_cast<uLong>(z.size())), Z_OK);
  out.resize(n);
  return out;
}

TEST(RunDeflate, InflatesToItsInput) {
  std::mt19937 rng(3);
  std::vector<std::vector<std::uint8_t>> inputs = {{}, {5}, {1, 1, 1, 1, 1, 1, 1, 1, 1, 1}};
  std::vector<std::uint8_t> runs(100000, 9);  // matches of 258, then a shorter tail
  for (std::size_t i = 0; i < runs.size(); i += 997) runs[i] = static_cast<std::uint8_t>(rng());
  inputs.push_back(runs);
  std::vector<std::uint8_t> noise(5000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  inputs.push_back(noise);
  for (const auto& in : inputs) {
    for (const std::size_t row : {std::size_t{7}, std::size_t{1501}, std::size_t{40000}}) {  // 40000: beyond the window
      std::vector<std::uint8_t> z;
      detail::deflate_runs(in, row, 3, z);
      EXPECT_EQ(inflate_all(z, in.size()), in) << in.size() << " bytes, rows of " << row;
    }
  }
}

}  // namespace
}  // namespace covernet::raster
