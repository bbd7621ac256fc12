// covernet's PNG encoder and decoder. The encoder: every compression level decodes to the
// pixels encoded, on images that exercise the run encoder's cases, and its IDAT inflates
// (zlib) to the scanlines the header promises; the run encoder's zlib stream inflates to
// its input. The decoder: PNGs built here from the spec's filter formulas, zlib's compress
// and crc32 (and, in parity_test.cpp, the devkit's PNGs written by cv2 / libpng) decode
// to the pixels they hold; broken ones are refused with the path and the reason.

#include "covernet/raster/png.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/raster/detail/run_deflate.hpp"

namespace covernet::raster {
namespace {

namespace fs = std::filesystem;
using namespace std::string_literals;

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

// ---- Grey images and random pixels through covernet's encoder and decoder ----

std::vector<std::uint8_t> random_bytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> out(n);
  for (auto& b : out) b = static_cast<std::uint8_t>(byte(rng));
  return out;
}

// Flat regions and runs one byte long (the run encoder's left matches at distance 1),
// then a noisy last row.
GrayImage test_gray(int rows, int cols) {
  GrayImage im;
  im.rows = rows;
  im.cols = cols;
  im.gray.assign(static_cast<std::size_t>(rows) * cols, 0);
  const std::vector<std::uint8_t> noise = random_bytes(static_cast<std::size_t>(cols), 11);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      std::uint8_t& px = im.gray[static_cast<std::size_t>(r) * cols + c];
      px = r == rows - 1 ? noise[c] : c > cols / 2 ? 255 : static_cast<std::uint8_t>(r);
    }
  }
  return im;
}

const std::vector<std::pair<int, int>> kOddSizes = {{1, 1}, {1, 50}, {5, 1}, {2, 3}, {17, 37}, {33, 64}, {9, 130}};

TEST(Png, RandomRgbPixelsRoundTripAtEveryLevel) {
  const fs::path dir = covernet::testing::temp_dir("png_rgb");
  unsigned seed = 1;
  for (const auto& [rows, cols] : kOddSizes) {
    Image im;
    im.rows = rows;
    im.cols = cols;
    im.rgb = random_bytes(static_cast<std::size_t>(rows) * cols * 3, seed++);
    for (int level = 0; level <= 9; ++level) {
      const fs::path path = dir / (std::to_string(level) + ".png");
      write_png(path, im, level);
      const Image back = read_png(path);
      ASSERT_EQ(back.rows, rows);
      ASSERT_EQ(back.cols, cols);
      EXPECT_EQ(back.rgb, im.rgb) << rows << " x " << cols << " at level " << level;
    }
  }
}

TEST(Png, GreyImagesRoundTripAtEveryLevel) {
  const fs::path dir = covernet::testing::temp_dir("png_gray");
  unsigned seed = 100;
  for (const auto& [rows, cols] : kOddSizes) {
    GrayImage random;
    random.rows = rows;
    random.cols = cols;
    random.gray = random_bytes(static_cast<std::size_t>(rows) * cols, seed++);
    for (const GrayImage& im : {random, test_gray(rows, cols)}) {
      for (int level = 0; level <= 9; ++level) {
        const fs::path path = dir / (std::to_string(level) + ".png");
        write_png(path, im, level);
        const GrayImage back = read_png_gray(path);
        ASSERT_EQ(back.rows, rows);
        ASSERT_EQ(back.cols, cols);
        EXPECT_EQ(back.gray, im.gray) << rows << " x " << cols << " at level " << level;
        // read_png of the same file: the grey replicated to three channels.
        const Image rgb = read_png(path);
        ASSERT_EQ(rgb.rgb.size(), im.gray.size() * 3);
        for (std::size_t i = 0; i < im.gray.size(); ++i) {
          ASSERT_EQ(rgb.rgb[3 * i], im.gray[i]);
          ASSERT_EQ(rgb.rgb[3 * i + 1], im.gray[i]);
          ASSERT_EQ(rgb.rgb[3 * i + 2], im.gray[i]);
        }
      }
    }
  }
}

TEST(Png, GreyEncodeChecksLikeRgb) {
  std::vector<std::uint8_t> out;
  EXPECT_THROW(encode_png(test_gray(2, 2), 10, out), std::invalid_argument);
  EXPECT_THROW(encode_png(test_gray(2, 2), -1, out), std::invalid_argument);
  GrayImage wrong = test_gray(2, 2);
  wrong.gray.pop_back();
  EXPECT_THROW(encode_png(wrong, 1, out), std::invalid_argument);
  EXPECT_THROW(encode_png(GrayImage{}, 1, out), std::invalid_argument);
}

// ---- PNGs built here, independently of covernet's encoder and decoder ----

struct TestChunk {
  std::string type;
  std::vector<std::uint8_t> data;
};

void append_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

// Signature, then each chunk as length, type, data and the CRC-32 of type and data.
std::vector<std::uint8_t> png_file(const std::vector<TestChunk>& chunks) {
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (const TestChunk& chunk : chunks) {
    append_u32(out, static_cast<std::uint32_t>(chunk.data.size()));
    std::vector<std::uint8_t> typed(chunk.type.begin(), chunk.type.end());
    typed.insert(typed.end(), chunk.data.begin(), chunk.data.end());
    out.insert(out.end(), typed.begin(), typed.end());
    append_u32(out, static_cast<std::uint32_t>(::crc32(0L, typed.data(), static_cast<uInt>(typed.size()))));
  }
  return out;
}

std::vector<std::uint8_t> ihdr(std::uint32_t width, std::uint32_t height, std::uint8_t color_type,
                               std::uint8_t bit_depth = 8, std::uint8_t compression = 0, std::uint8_t filter = 0,
                               std::uint8_t interlace = 0) {
  std::vector<std::uint8_t> out;
  append_u32(out, width);
  append_u32(out, height);
  for (const std::uint8_t b : {bit_depth, color_type, compression, filter, interlace}) out.push_back(b);
  return out;
}

std::vector<std::uint8_t> zlib_compress(const std::vector<std::uint8_t>& raw) {
  std::vector<std::uint8_t> out(::compressBound(static_cast<uLong>(raw.size())));
  uLongf n = static_cast<uLongf>(out.size());
  EXPECT_EQ(::compress(out.data(), &n, raw.data(), static_cast<uLong>(raw.size())), Z_OK);
  out.resize(n);
  return out;
}

// PNG spec §9.2-9.4 as the spec writes them: Filt(x) = Orig(x) - predictor, where a is
// the original byte bpp to the left, b the one above, c the one above a (0 outside the
// image), Average is floor((a + b) / 2) without overflow and Paeth picks the nearest of
// a, b, c to a + b - c, ties to a, then b.
int spec_predictor(int filter, int a, int b, int c) {
  switch (filter) {
    case 0: return 0;
    case 1: return a;
    case 2: return b;
    case 3: return (a + b) / 2;
    default: {
      const int p = a + b - c;
      const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      if (pa <= pb && pa <= pc) return a;
      if (pb <= pc) return b;
      return c;
    }
  }
}

// The scanlines of `raw` (rows of row_bytes), row r filtered by filters[r % size].
std::vector<std::uint8_t> filtered_scanlines(const std::vector<std::uint8_t>& raw, std::size_t rows,
                                             std::size_t row_bytes, std::size_t bpp, const std::vector<int>& filters) {
  std::vector<std::uint8_t> out;
  for (std::size_t r = 0; r < rows; ++r) {
    const int filter = filters[r % filters.size()];
    out.push_back(static_cast<std::uint8_t>(filter));
    for (std::size_t x = 0; x < row_bytes; ++x) {
      const auto orig = [&](std::size_t row, std::size_t col) { return int{raw[row * row_bytes + col]}; };
      const int a = x >= bpp ? orig(r, x - bpp) : 0;
      const int b = r > 0 ? orig(r - 1, x) : 0;
      const int c = r > 0 && x >= bpp ? orig(r - 1, x - bpp) : 0;
      out.push_back(static_cast<std::uint8_t>(orig(r, x) - spec_predictor(filter, a, b, c)));
    }
  }
  return out;
}

void write_bytes(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream os(path, std::ios::binary);
  os.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(os.good()) << path;
}

class HandBuiltPng : public ::testing::Test {
 protected:
  fs::path write(const std::vector<std::uint8_t>& bytes) {
    const fs::path path = dir_ / ("f" + std::to_string(count_++) + ".png");
    write_bytes(path, bytes);
    return path;
  }
  Image decode(const std::vector<std::uint8_t>& bytes) { return read_png(write(bytes)); }

  // read_png (read_png_gray when `gray`) of `bytes` throws an InputError that names the
  // file and says `reason`.
  void expect_refused(const std::vector<std::uint8_t>& bytes, const std::string& reason, bool gray = false) {
    const fs::path path = write(bytes);
    try {
      if (gray) {
        read_png_gray(path);
      } else {
        read_png(path);
      }
      ADD_FAILURE() << "no InputError; expected one saying \"" << reason << "\"";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path.string() + ": "), std::string::npos) << what;
      EXPECT_NE(what.find(reason), std::string::npos) << "expected \"" << reason << "\" in: " << what;
    }
  }

  fs::path dir_ = covernet::testing::temp_dir("png_hand");
  int count_ = 0;
};

constexpr std::size_t kRows = 9, kCols = 13;  // 13 * 3 = 39 bytes a row: not a multiple of 16

// A kRows x kCols PNG of `raw` (colour type `color_type`, `bpp` bytes a pixel) filtered
// row by row as `filters` says.
std::vector<std::uint8_t> filtered_png(const std::vector<std::uint8_t>& raw, std::uint8_t color_type, std::size_t bpp,
                                       const std::vector<int>& filters) {
  const auto lines = filtered_scanlines(raw, kRows, kCols * bpp, bpp, filters);
  return png_file({{"IHDR", ihdr(kCols, kRows, color_type)}, {"IDAT", zlib_compress(lines)}, {"IEND", {}}});
}

TEST_F(HandBuiltPng, EveryFilterTypeDecodesToTheOriginalPixels) {
  const std::vector<std::uint8_t> rgb = random_bytes(kRows * kCols * 3, 21);
  const std::vector<std::uint8_t> gray = random_bytes(kRows * kCols, 22);
  for (int filter = 0; filter <= 4; ++filter) {
    const Image back = decode(filtered_png(rgb, 2, 3, {filter}));
    ASSERT_EQ(back.rows, static_cast<int>(kRows));
    ASSERT_EQ(back.cols, static_cast<int>(kCols));
    EXPECT_EQ(back.rgb, rgb) << "RGB, filter type " << filter;
    EXPECT_EQ(read_png_gray(write(filtered_png(gray, 0, 1, {filter}))).gray, gray) << "grey, filter type " << filter;
  }
}

TEST_F(HandBuiltPng, FilterTypesMixedAcrossRowsDecode) {
  const std::vector<std::uint8_t> rgb = random_bytes(kRows * kCols * 3, 23);
  EXPECT_EQ(decode(filtered_png(rgb, 2, 3, {4, 1, 0, 3, 2, 4, 4, 3, 1})).rgb, rgb);
  const std::vector<std::uint8_t> rgba = random_bytes(kRows * kCols * 4, 24);
  const Image back = decode(filtered_png(rgba, 6, 4, {3, 4, 2, 1, 0}));
  for (std::size_t p = 0; p < kRows * kCols; ++p) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(back.rgb[3 * p + k], rgba[4 * p + k]) << "pixel " << p;
  }
}

// Scanlines worked out by hand, for cases a formula shared by mistake with the decoder
// would hide: Average of a + b > 255 (no 8-bit overflow) and a Paeth tie of b and c (b wins).
TEST_F(HandBuiltPng, HandWorkedAverageAndPaethScanlines) {
  // 2 x 2 grey [200 250; 240 100]. Row 1, Average: 240 - 200/2 = 140; 100 - (240 + 250)/2 = -145 = 111.
  const std::vector<std::uint8_t> average = {0, 200, 250, 3, 140, 111};
  const fs::path average_png =
      write(png_file({{"IHDR", ihdr(2, 2, 0)}, {"IDAT", zlib_compress(average)}, {"IEND", {}}}));
  EXPECT_EQ(read_png_gray(average_png).gray, (std::vector<std::uint8_t>{200, 250, 240, 100}));
  // 2 x 2 grey [20 40; 10 45]. Row 1, Paeth: x0 predicts b = 20 (10 - 20 = 246); x1 has
  // a = 10, b = 40, c = 20, p = 30, |p-a| = 20, |p-b| = 10, |p-c| = 10: b, so 45 - 40 = 5.
  const std::vector<std::uint8_t> paeth = {0, 20, 40, 4, 246, 5};
  const fs::path paeth_png = write(png_file({{"IHDR", ihdr(2, 2, 0)}, {"IDAT", zlib_compress(paeth)}, {"IEND", {}}}));
  EXPECT_EQ(read_png_gray(paeth_png).gray, (std::vector<std::uint8_t>{20, 40, 10, 45}));
}

TEST_F(HandBuiltPng, IdatSplitOverThreeChunksAndAncillaryChunksAreRead) {
  const std::vector<std::uint8_t> rgb = random_bytes(kRows * kCols * 3, 25);
  const auto z = zlib_compress(filtered_scanlines(rgb, kRows, kCols * 3, 3, {4, 2, 1, 3}));
  ASSERT_GT(z.size(), 10u);
  const std::size_t third = z.size() / 3;
  const std::vector<std::uint8_t> part1(z.begin(), z.begin() + 1), part2(z.begin() + 1, z.begin() + third),
      part3(z.begin() + third, z.end());
  const std::string text = "Comment\0made by png_test"s;
  const auto bytes = png_file({{"IHDR", ihdr(kCols, kRows, 2)},
                               {"tEXt", {text.begin(), text.end()}},
                               {"IDAT", part1},
                               {"IDAT", part2},
                               {"IDAT", part3},
                               {"zzZz", {1, 2, 3}},  // private, ancillary, unknown
                               {"IEND", {}}});
  EXPECT_EQ(decode(bytes).rgb, rgb);
}

TEST_F(HandBuiltPng, PaletteGreyAlphaAndRgbaDecodeToRgb) {
  const std::vector<std::uint8_t> palette = {255, 0, 0, 0, 128, 0, 10, 20, 30, 7, 7, 200};
  std::vector<std::uint8_t> indices = random_bytes(kRows * kCols, 26);
  for (auto& i : indices) i %= 4;
  const auto lines = filtered_scanlines(indices, kRows, kCols, 1, {0, 1, 4});
  const Image from_palette = decode(
      png_file({{"IHDR", ihdr(kCols, kRows, 3)}, {"PLTE", palette}, {"IDAT", zlib_compress(lines)}, {"IEND", {}}}));
  ASSERT_EQ(from_palette.rgb.size(), kRows * kCols * 3);
  for (std::size_t p = 0; p < indices.size(); ++p) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(from_palette.rgb[3 * p + k], palette[3 * indices[p] + k]) << "pixel " << p;
  }

  const std::vector<std::uint8_t> gray_alpha = random_bytes(kRows * kCols * 2, 27);
  const Image from_gray_alpha = decode(filtered_png(gray_alpha, 4, 2, {1, 3, 4}));
  ASSERT_EQ(from_gray_alpha.rgb.size(), kRows * kCols * 3);
  for (std::size_t p = 0; p < kRows * kCols; ++p) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(from_gray_alpha.rgb[3 * p + k], gray_alpha[2 * p]) << "pixel " << p;
  }

  const std::vector<std::uint8_t> rgba = random_bytes(kRows * kCols * 4, 28);
  const Image from_rgba = decode(filtered_png(rgba, 6, 4, {4}));
  ASSERT_EQ(from_rgba.rgb.size(), kRows * kCols * 3);
  for (std::size_t p = 0; p < kRows * kCols; ++p) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(from_rgba.rgb[3 * p + k], rgba[4 * p + k]) << "pixel " << p;
  }
}

// A valid 9 x 13 RGB PNG's chunks, for the error tests to break one thing each.
std::vector<TestChunk> valid_chunks(const std::vector<std::uint8_t>& lines) {
  return {{"IHDR", ihdr(kCols, kRows, 2)}, {"IDAT", zlib_compress(lines)}, {"IEND", {}}};
}

TEST_F(HandBuiltPng, BrokenFilesAreRefusedWithThePathAndTheReason) {
  const std::vector<std::uint8_t> rgb = random_bytes(kRows * kCols * 3, 29);
  const auto lines = filtered_scanlines(rgb, kRows, kCols * 3, 3, {0});
  const auto good = png_file(valid_chunks(lines));
  ASSERT_EQ(decode(good).rgb, rgb);  // the files below differ from a good one in one thing

  auto bad_signature = good;
  bad_signature[1] = 'Q';
  expect_refused(bad_signature, "signature");

  auto bad_crc = good;
  bad_crc[bad_crc.size() - 13] ^= 0x01;  // the last byte of IDAT's CRC (IEND is the last 12 bytes)
  expect_refused(bad_crc, "chunk IDAT at byte 33: CRC");

  auto flipped_data = good;
  flipped_data[45] ^= 0x80;  // inside IDAT's data: its CRC no longer matches
  expect_refused(flipped_data, "does not match");

  expect_refused({good.begin(), good.end() - 20}, "truncated: chunk IDAT at byte 33 runs past the end");
  expect_refused({good.begin(), good.end() - 12}, "truncated");  // no IEND
  expect_refused({good.begin(), good.begin() + 20}, "truncated: chunk IHDR");
  expect_refused({good.begin(), good.begin() + 5}, "signature");

  auto with_ihdr = [&](std::vector<std::uint8_t> header) {
    auto chunks = valid_chunks(lines);
    chunks[0].data = std::move(header);
    return png_file(chunks);
  };
  expect_refused(with_ihdr(ihdr(kCols, kRows, 2, 16)), "bit depth 16: only 8-bit");
  expect_refused(with_ihdr(ihdr(kCols, kRows, 2, 4)), "bit depth 4");
  expect_refused(with_ihdr(ihdr(kCols, kRows, 2, 8, 0, 0, 1)), "interlaced");
  expect_refused(with_ihdr(ihdr(kCols, kRows, 2, 8, 1)), "compression method 1");
  expect_refused(with_ihdr(ihdr(kCols, kRows, 2, 8, 0, 1)), "filter method 1");
  expect_refused(with_ihdr(ihdr(kCols, kRows, 5)), "colour type 5");
  expect_refused(with_ihdr(ihdr(0, kRows, 2)), "width 0");

  auto unknown_critical = valid_chunks(lines);
  unknown_critical.insert(unknown_critical.begin() + 1, TestChunk{"CUST", {1, 2, 3}});
  expect_refused(png_file(unknown_critical), "chunk CUST at byte 33 is critical");

  auto not_letters = valid_chunks(lines);
  not_letters.insert(not_letters.begin() + 1, TestChunk{"\x01" "BCD", {}});
  expect_refused(png_file(not_letters), "chunk at byte 33: its type, bytes 01 42 43 44, is not four ASCII letters");

  auto ihdr_second = valid_chunks(lines);
  std::swap(ihdr_second[0], ihdr_second[1]);
  expect_refused(png_file(ihdr_second), "the first chunk is IDAT, not IHDR");

  auto after_iend = good;
  after_iend.push_back(0);
  expect_refused(after_iend, "1 byte after the IEND chunk");

  auto one_short = valid_chunks(lines);
  one_short[1].data = zlib_compress({lines.begin(), lines.end() - 1});
  expect_refused(png_file(one_short), "1 short");

  auto one_long = valid_chunks(lines);
  auto longer = lines;
  longer.push_back(0);
  one_long[1].data = zlib_compress(longer);
  expect_refused(png_file(one_long), "too long");

  auto cut_stream = valid_chunks(lines);
  cut_stream[1].data.resize(cut_stream[1].data.size() / 2);  // a zlib stream without its end (CRC made anew)
  expect_refused(png_file(cut_stream), "cut off");

  auto after_stream = valid_chunks(lines);
  after_stream[1].data.push_back(0);
  expect_refused(png_file(after_stream), "1 byte in IDAT after the end of the zlib stream");

  auto bad_adler = valid_chunks(lines);
  bad_adler[1].data.back() ^= 0x01;  // the Adler-32 (CRC made anew): zlib refuses the stream
  expect_refused(png_file(bad_adler), "not a valid zlib stream");

  auto bad_filter = lines;
  bad_filter[(kCols * 3 + 1) * 4] = 5;  // row 4's filter byte
  expect_refused(png_file(valid_chunks(bad_filter)), "row 4: filter type 5");

  auto no_idat = valid_chunks(lines);
  no_idat.erase(no_idat.begin() + 1);
  expect_refused(png_file(no_idat), "no IDAT");

  expect_refused(good, "colour type 2 (RGB)", /*gray=*/true);
}

TEST_F(HandBuiltPng, BrokenPalettesAreRefused) {
  std::vector<std::uint8_t> indices(kRows * kCols, 1);
  indices[kCols * 2 + 5] = 3;  // row 2, column 5: past a palette of 3 entries
  const auto z = zlib_compress(filtered_scanlines(indices, kRows, kCols, 1, {0}));
  const std::vector<std::uint8_t> palette = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  expect_refused(png_file({{"IHDR", ihdr(kCols, kRows, 3)}, {"PLTE", palette}, {"IDAT", z}, {"IEND", {}}}),
                 "row 2, column 5: palette index 3, but PLTE has 3 entries");
  expect_refused(png_file({{"IHDR", ihdr(kCols, kRows, 3)}, {"IDAT", z}, {"IEND", {}}}), "without a PLTE");
  expect_refused(png_file({{"IHDR", ihdr(kCols, kRows, 3)}, {"PLTE", {1, 2}}, {"IDAT", z}, {"IEND", {}}}),
                 "not 1..256 RGB entries");
  expect_refused(png_file({{"IHDR", ihdr(kCols, kRows, 3)}, {"IDAT", z}, {"PLTE", palette}, {"IEND", {}}}),
                 "comes after IDAT");
}

// Never a read past the buffer, never anything but InputError: every prefix of a file
// (with and without a palette and ancillary chunk) is refused.
TEST_F(HandBuiltPng, EveryTruncationIsRefused) {
  std::vector<std::uint8_t> indices(kRows * kCols, 0);
  const auto bytes = png_file({{"IHDR", ihdr(kCols, kRows, 3)},
                               {"PLTE", {1, 2, 3}},
                               {"tEXt", {'a', 0, 'b'}},
                               {"IDAT", zlib_compress(filtered_scanlines(indices, kRows, kCols, 1, {0}))},
                               {"IEND", {}}});
  ASSERT_EQ(decode(bytes).rgb.size(), kRows * kCols * 3);
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    SCOPED_TRACE("the first " + std::to_string(n) + " bytes");
    expect_refused({bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n)}, n < 8 ? "signature" : "truncated");
  }
}

TEST(Png, MissingFileIsAnInputErrorNamingIt) {
  const fs::path path = covernet::testing::temp_dir("png_missing") / "absent.png";
  EXPECT_THROW(read_png(path), InputError);
  EXPECT_THROW(read_png_gray(path), InputError);
}

// The encoder's grey IDAT, inflated by zlib alone: rows of a filter byte (None at levels 0
// and 1, Up from 2 on) and the row, or its difference from the row above.
TEST(Png, GreyEncoderWritesTheScanlinesItsHeaderPromises) {
  const GrayImage im = test_gray(17, 37);
  for (int level = 0; level <= 9; ++level) {
    std::vector<std::uint8_t> bytes;
    encode_png(im, level, bytes);
    // IHDR: width 37, height 17, 8-bit grey, no interlace.
    const std::vector<std::uint8_t> header = {0, 0, 0, 13, 'I', 'H', 'D', 'R', 0, 0, 0, 37, 0, 0, 0, 17, 8, 0, 0, 0, 0};
    ASSERT_EQ(std::vector<std::uint8_t>(bytes.begin() + 8, bytes.begin() + 29), header);
    const std::size_t idat_at = 8 + 25;
    const std::uint32_t length = (std::uint32_t{bytes[idat_at]} << 24) | (std::uint32_t{bytes[idat_at + 1]} << 16) |
                                 (std::uint32_t{bytes[idat_at + 2]} << 8) | bytes[idat_at + 3];
    ASSERT_EQ(std::string(bytes.begin() + idat_at + 4, bytes.begin() + idat_at + 8), "IDAT");
    const std::vector<std::uint8_t> z(bytes.begin() + idat_at + 8, bytes.begin() + idat_at + 8 + length);
    const auto lines = inflate_all(z, 17 * 38);
    ASSERT_EQ(lines.size(), 17u * 38u) << "level " << level;
    const int filter = level < 2 ? 0 : 2;
    EXPECT_EQ(lines, filtered_scanlines(im.gray, 17, 37, 1, {filter})) << "level " << level;
  }
}

}  // namespace
}  // namespace covernet::raster
