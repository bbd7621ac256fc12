#pragma once
// covernet's PNG decoder (zlib's inflate for the stream), for the 8-bit, non-interlaced
// PNGs that covernet, the devkit (cv2 / libpng) and the synthetic world write. It replaced
// OpenCV's imdecode so that the raster module no longer links opencv_imgcodecs (and,
// through it, GDAL and dozens of libraries).
//
// Strict by design: every chunk's CRC is checked, IHDR must come first and IEND last,
// unknown critical chunks are refused (ancillary ones are skipped), and the inflated
// scanlines must be exactly as long as the header says. Every failure is an InputError
// "<where>: <what is wrong>". Time is linear in the file and the image; memory grows with
// the data actually inflated, not with what a (possibly corrupt) header claims.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace covernet::raster::detail {

// PNG colour types (PNG spec §11.2.2); only bit depth 8 is read.
inline constexpr std::uint8_t kColorGray = 0, kColorRgb = 2, kColorPalette = 3, kColorGrayAlpha = 4, kColorRgba = 6;

// "colour type 2 (RGB)", for messages.
std::string describe_color_type(std::uint8_t color_type);

struct DecodedPng {
  int rows = 0, cols = 0;
  std::uint8_t color_type = kColorRgb;
  std::size_t channels = 3;           // bytes a pixel: 1 grey / palette, 2 grey+alpha, 3 RGB, 4 RGBA
  std::vector<std::uint8_t> samples;  // row-major, unfiltered, `channels` bytes a pixel
  std::vector<std::uint8_t> palette;  // colour type 3: RGB triples; every index in samples is valid
};

// Decodes the PNG file `file`. InputError located at `where` (the path) for anything
// that is not a well-formed PNG of the supported kind.
DecodedPng decode_png(std::span<const std::uint8_t> file, const std::string& where);

}  // namespace covernet::raster::detail
