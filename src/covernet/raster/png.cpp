#include "covernet/raster/png.hpp"

#include <zlib.h>

#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/raster/detail/png_decode.hpp"
#include "covernet/raster/detail/run_deflate.hpp"

namespace covernet::raster {

namespace {

constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint8_t kFilterNone = 0, kFilterUp = 2;

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

// Appends a chunk whose data the caller has already appended from `data_start` on
// (length and type go in front of it: the data is written once, in place).
void close_chunk(std::vector<std::uint8_t>& out, std::size_t length_at) {
  const std::size_t data_start = length_at + 8;
  const auto length = static_cast<std::uint32_t>(out.size() - data_start);
  for (int i = 0; i < 4; ++i) out[length_at + i] = static_cast<std::uint8_t>(length >> (24 - 8 * i));
  const uLong crc = ::crc32(::crc32(0L, Z_NULL, 0), out.data() + length_at + 4, static_cast<uInt>(length + 4));
  put_u32(out, static_cast<std::uint32_t>(crc));
}

std::size_t open_chunk(std::vector<std::uint8_t>& out, const char type[4]) {
  const std::size_t at = out.size();
  put_u32(out, 0);  // length, filled in by close_chunk
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(type[i]));
  return at;
}

// The pixels to encode: row-major, `channels` bytes a pixel (3 RGB, 1 grey).
struct PixelRows {
  int rows = 0, cols = 0;
  std::size_t channels = 3;
  std::span<const std::uint8_t> bytes;
  std::size_t row_bytes() const { return static_cast<std::size_t>(cols) * channels; }
};

// The scanlines PNG compresses: one filter byte, then the row (Up: minus the row above).
void scanlines(const PixelRows& image, std::uint8_t filter, std::vector<std::uint8_t>& lines) {
  const std::size_t row = image.row_bytes();
  lines.resize((row + 1) * static_cast<std::size_t>(image.rows));
  for (int r = 0; r < image.rows; ++r) {
    const std::uint8_t* src = image.bytes.data() + r * row;
    std::uint8_t* dst = lines.data() + r * (row + 1);
    dst[0] = filter;
    if (filter == kFilterUp && r > 0) {
      for (std::size_t i = 0; i < row; ++i) dst[1 + i] = static_cast<std::uint8_t>(src[i] - src[i - row]);
    } else {
      std::memcpy(dst + 1, src, row);
    }
  }
}

void zlib_deflate(const std::vector<std::uint8_t>& lines, int level, std::vector<std::uint8_t>& out) {
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw std::runtime_error("encode_png: deflateInit2 failed");
  }
  const std::size_t start = out.size();
  out.resize(start + deflateBound(&z, static_cast<uLong>(lines.size())));
  z.next_in = const_cast<Bytef*>(lines.data());
  z.avail_in = static_cast<uInt>(lines.size());
  z.next_out = out.data() + start;
  z.avail_out = static_cast<uInt>(out.size() - start);
  const int rc = deflate(&z, Z_FINISH);
  out.resize(start + z.total_out);
  deflateEnd(&z);
  if (rc != Z_STREAM_END) throw std::runtime_error("encode_png: deflate did not finish");
}

// Both encode_pngs: the checks, then signature, IHDR, one IDAT and IEND.
void encode_pixels(const PixelRows& image, std::uint8_t color_type, int compression_level,
                   std::vector<std::uint8_t>& out) {
  if (image.rows <= 0 || image.cols <= 0 ||
      image.bytes.size() != static_cast<std::size_t>(image.rows) * image.row_bytes()) {
    throw std::invalid_argument("encode_png: image of " + std::to_string(image.rows) + " x " +
                                std::to_string(image.cols) + " with " + std::to_string(image.bytes.size()) + " bytes");
  }
  if (const std::string why = png_compression_problem(compression_level); !why.empty()) {
    throw std::invalid_argument("encode_png: " + why);
  }
  // Per thread: a split's rasters are all of one size, so after the first nothing is allocated.
  thread_local std::vector<std::uint8_t> lines;
  out.clear();
  for (const std::uint8_t b : kSignature) out.push_back(b);
  std::size_t at = open_chunk(out, "IHDR");
  put_u32(out, static_cast<std::uint32_t>(image.cols));
  put_u32(out, static_cast<std::uint32_t>(image.rows));
  const std::uint8_t ihdr[5] = {8, color_type, 0, 0, 0};  // 8-bit, deflate, adaptive filters, no interlace
  for (const std::uint8_t b : ihdr) out.push_back(b);
  close_chunk(out, at);
  at = open_chunk(out, "IDAT");
  const std::size_t line_bytes = image.row_bytes() + 1;
  if (compression_level == 1) {
    scanlines(image, kFilterNone, lines);  // the run encoder matches the row above itself
    out.reserve(out.size() + lines.size() / 8);
    detail::deflate_runs(lines, line_bytes, image.channels, out);
  } else {
    scanlines(image, compression_level == 0 ? kFilterNone : kFilterUp, lines);
    zlib_deflate(lines, compression_level, out);
  }
  close_chunk(out, at);
  at = open_chunk(out, "IEND");
  close_chunk(out, at);
}

void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  io::write_file_atomic(path, [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

detail::DecodedPng decode_file(const std::filesystem::path& path) {
  const std::string file = io::read_file(path);
  return detail::decode_png({reinterpret_cast<const std::uint8_t*>(file.data()), file.size()}, path.string());
}

// As cv::IMREAD_COLOR did: grey replicated to three channels, alpha dropped (not
// composited over anything), palette indices looked up.
Image rgb_of(detail::DecodedPng png) {
  Image image;
  image.rows = png.rows;
  image.cols = png.cols;
  if (png.color_type == detail::kColorRgb) {
    image.rgb = std::move(png.samples);
    return image;
  }
  const std::size_t pixels = static_cast<std::size_t>(png.rows) * static_cast<std::size_t>(png.cols);
  image.rgb.resize(pixels * 3);
  for (std::size_t p = 0; p < pixels; ++p) {
    const std::uint8_t* from = png.samples.data() + p * png.channels;
    std::uint8_t* to = image.rgb.data() + p * 3;
    if (png.color_type == detail::kColorPalette) {
      std::memcpy(to, png.palette.data() + std::size_t{from[0]} * 3, 3);
    } else if (png.color_type == detail::kColorGray || png.color_type == detail::kColorGrayAlpha) {
      to[0] = to[1] = to[2] = from[0];
    } else {  // RGBA
      std::memcpy(to, from, 3);
    }
  }
  return image;
}

}  // namespace

std::string png_compression_problem(int level) {
  if (level >= 0 && level <= 9) return "";
  return "compression level " + std::to_string(level) + " is outside 0..9 (0: none, 1: fastest, 9: smallest)";
}

void encode_png(const Image& image, int compression_level, std::vector<std::uint8_t>& out) {
  encode_pixels({image.rows, image.cols, 3, image.rgb}, detail::kColorRgb, compression_level, out);
}

void encode_png(const GrayImage& image, int compression_level, std::vector<std::uint8_t>& out) {
  encode_pixels({image.rows, image.cols, 1, image.gray}, detail::kColorGray, compression_level, out);
}

void write_png(const std::filesystem::path& path, const Image& image, int compression_level) {
  thread_local std::vector<std::uint8_t> bytes;
  encode_png(image, compression_level, bytes);
  write_bytes(path, bytes);
}

void write_png(const std::filesystem::path& path, const GrayImage& image, int compression_level) {
  thread_local std::vector<std::uint8_t> bytes;
  encode_png(image, compression_level, bytes);
  write_bytes(path, bytes);
}

Image read_png(const std::filesystem::path& path) {
  return rgb_of(decode_file(path));
}

GrayImage read_png_gray(const std::filesystem::path& path) {
  detail::DecodedPng png = decode_file(path);
  if (png.color_type != detail::kColorGray) {
    throw InputError(located(path.string(), detail::describe_color_type(png.color_type) +
                                                ": read_png_gray reads only grey PNGs (colour type 0)"));
  }
  return {png.rows, png.cols, std::move(png.samples)};
}

}  // namespace covernet::raster
