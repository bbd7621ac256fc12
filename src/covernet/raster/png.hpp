#pragma once
// Rasters as 8-bit RGB PNG files (the devkit's references are saved that way).
//
// The encoder is covernet's own (zlib for the stream): a split of 838 rasters spent most
// of its time in OpenCV's PNG encoder, whose explicit compression levels also switch on
// libpng's slow adaptive filtering. Compression levels:
//   0     stored, no compression (~733 KiB for 500 x 500, the fastest to write and read)
//   1     runs against the row above and the pixel to the left, fixed Huffman codes
//         (detail/run_deflate.hpp): the default, several times faster than zlib
//   2..9  zlib's deflate at that level over the PNG "Up" filter: smaller, slower
// docs/raster.md has the measured times and sizes. Every level decodes to the same pixels.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "covernet/raster/rasterizer.hpp"

namespace covernet::raster {

inline constexpr int kDefaultPngCompression = 1;

// "" when `level` is a valid compression level, else why not (for flag messages).
std::string png_compression_problem(int level);

// The PNG file bytes of `image` into `out` (cleared first; its capacity is reused).
// std::invalid_argument for an image whose size does not match its bytes or a level
// outside 0..9.
void encode_png(const Image& image, int compression_level, std::vector<std::uint8_t>& out);

// Writes `image` atomically (io::write_file_atomic: temporary, fsync, rename). InputError
// naming the path on failure.
void write_png(const std::filesystem::path& path, const Image& image,
               int compression_level = kDefaultPngCompression);
// Reads an RGB (or grey / RGBA: converted to RGB) PNG. InputError naming the path when it
// is missing or not a PNG.
Image read_png(const std::filesystem::path& path);

}  // namespace covernet::raster
