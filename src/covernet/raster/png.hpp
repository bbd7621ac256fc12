#pragma once
// Rasters as 8-bit RGB PNG files (the devkit's references are saved that way), and 8-bit
// grey ones (the synthetic world's drivable-area masks).
//
// The encoder is covernet's own (zlib for the stream): a split of 838 rasters spent most
// of its time in OpenCV's PNG encoder, whose explicit compression levels also switch on
// libpng's slow adaptive filtering. Compression levels:
//   0     stored, no compression (~733 KiB for 500 x 500, the fastest to write and read)
//   1     runs against the row above and the pixel to the left, fixed Huffman codes
//         (detail/run_deflate.hpp): the default, several times faster than zlib
//   2..9  zlib's deflate at that level over the PNG "Up" filter: smaller, slower
// docs/raster.md has the measured times and sizes. Every level decodes to the same pixels.
//
// The decoder is covernet's own too (detail/png_decode.hpp), so that the module needs no
// opencv_imgcodecs: 8-bit, non-interlaced PNGs of every colour type, each chunk's CRC checked.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "covernet/raster/rasterizer.hpp"

namespace covernet::raster {

inline constexpr int kDefaultPngCompression = 1;

// An 8-bit single-channel image (a mask): row-major, one byte a pixel.
struct GrayImage {
  int rows = 0;
  int cols = 0;
  std::vector<std::uint8_t> gray;
};

// "" when `level` is a valid compression level, else why not (for flag messages).
std::string png_compression_problem(int level);

// The PNG file bytes of `image` into `out` (cleared first; its capacity is reused).
// std::invalid_argument for an image whose size does not match its bytes or a level
// outside 0..9.
void encode_png(const Image& image, int compression_level, std::vector<std::uint8_t>& out);
// The same for a grey image (PNG colour type 0).
void encode_png(const GrayImage& image, int compression_level, std::vector<std::uint8_t>& out);

// Writes `image` atomically (io::write_file_atomic: temporary, fsync, rename). InputError
// naming the path on failure.
void write_png(const std::filesystem::path& path, const Image& image,
               int compression_level = kDefaultPngCompression);
void write_png(const std::filesystem::path& path, const GrayImage& image,
               int compression_level = kDefaultPngCompression);

// Reads an 8-bit PNG as RGB: grey is replicated to three channels, alpha dropped (not
// composited, as cv::IMREAD_COLOR did), a palette looked up. InputError naming the path
// and what is wrong when it is missing, not a PNG, corrupt (a CRC, the zlib stream, its
// length) or of a kind not read (another bit depth, interlaced).
Image read_png(const std::filesystem::path& path);
// Reads a grey PNG (colour type 0) as it is; InputError naming the colour type of any other.
GrayImage read_png_gray(const std::filesystem::path& path);

}  // namespace covernet::raster
