#include "covernet/raster/detail/png_decode.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>

#include "covernet/core/error.hpp"

namespace covernet::raster::detail {

namespace {

constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr std::uint32_t kMaxChunkLength = 0x7fffffff;  // PNG spec §5.3: lengths and sizes are < 2^31
constexpr std::size_t kChunkOverhead = 12;             // length, type, CRC

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw InputError(located(where, what)); }

std::uint32_t get_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

std::string hex32(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%08x", v);
  return text;
}

// "1 byte", "5 bytes".
std::string byte_count(std::size_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

bool is_ascii_letter(std::uint8_t c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

// A chunk type as its four letters, or as hex bytes when it is not letters (a corrupt
// file's bytes would otherwise reach the message raw).
std::string chunk_type_name(const std::uint8_t* type) {
  if (std::all_of(type, type + 4, is_ascii_letter)) return std::string(type, type + 4);
  char text[32];
  std::snprintf(text, sizeof text, "%02x %02x %02x %02x", type[0], type[1], type[2], type[3]);
  return text;
}

struct Chunk {
  std::size_t at = 0;  // offset of its length field, for messages
  std::string type;
  std::span<const std::uint8_t> data;
  std::size_t end() const { return at + kChunkOverhead + data.size(); }
  bool is(const char* name) const { return type == name; }
  // Ancillary chunks (lowercase first letter, §5.4) may be skipped by a decoder that does
  // not know them; critical ones may not.
  bool is_critical() const { return type[0] >= 'A' && type[0] <= 'Z'; }
  std::string name_at() const { return "chunk " + type + " at byte " + std::to_string(at); }
};

// The chunk starting at `at`, its bounds and CRC checked.
Chunk read_chunk(std::span<const std::uint8_t> file, std::size_t at, const std::string& where) {
  const std::size_t left = file.size() - at;
  if (left < 8) {
    fail(where, "truncated: the file ends inside the header of a chunk at byte " + std::to_string(at));
  }
  const std::uint32_t length = get_u32(file.data() + at);
  const std::uint8_t* type = file.data() + at + 4;
  Chunk chunk;
  chunk.at = at;
  chunk.type = chunk_type_name(type);
  if (!std::all_of(type, type + 4, is_ascii_letter)) {
    fail(where, "chunk at byte " + std::to_string(at) + ": its type, bytes " + chunk.type + ", is not four ASCII letters");
  }
  if (length > kMaxChunkLength) {
    fail(where, chunk.name_at() + ": length " + std::to_string(length) + " is over the PNG limit of 2^31 - 1");
  }
  if (left - 8 < std::size_t{length} + 4) {
    fail(where, "truncated: " + chunk.name_at() + " runs past the end of the file (" + std::to_string(length) +
                    " data bytes and a 4-byte CRC, " + std::to_string(left - 8) + " bytes left)");
  }
  chunk.data = file.subspan(at + 8, length);
  const std::uint32_t stored = get_u32(file.data() + at + 8 + length);
  const auto computed = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), type, length + 4));
  if (stored != computed) {
    fail(where, chunk.name_at() + ": CRC " + hex32(stored) + " does not match " + hex32(computed) +
                    " computed from its type and data (the file is corrupt)");
  }
  return chunk;
}

struct Header {
  std::uint32_t width = 0, height = 0;
  std::uint8_t bit_depth = 0, color_type = 0, compression = 0, filter = 0, interlace = 0;
};

std::size_t channels_of(std::uint8_t color_type) {
  switch (color_type) {
    case kColorGray: return 1;
    case kColorRgb: return 3;
    case kColorPalette: return 1;
    case kColorGrayAlpha: return 2;
    case kColorRgba: return 4;
    default: return 0;
  }
}

// IHDR, refusing what this decoder does not read, each with its own reason.
Header parse_header(const Chunk& ihdr, const std::string& where) {
  if (ihdr.data.size() != 13) {
    fail(where, ihdr.name_at() + ": " + std::to_string(ihdr.data.size()) + " data bytes, not 13");
  }
  const std::uint8_t* d = ihdr.data.data();
  Header h;
  h.width = get_u32(d);
  h.height = get_u32(d + 4);
  h.bit_depth = d[8];
  h.color_type = d[9];
  h.compression = d[10];
  h.filter = d[11];
  h.interlace = d[12];
  if (h.width == 0 || h.height == 0 || h.width > kMaxChunkLength || h.height > kMaxChunkLength) {
    fail(where,
         "IHDR: width " + std::to_string(h.width) + " and height " + std::to_string(h.height) + " must be 1..2^31 - 1");
  }
  if (channels_of(h.color_type) == 0) {
    fail(where, "IHDR: colour type " + std::to_string(h.color_type) + " is not one of 0, 2, 3, 4, 6");
  }
  if (h.bit_depth != 8) {
    fail(where, "bit depth " + std::to_string(h.bit_depth) + ": only 8-bit PNGs are read");
  }
  if (h.compression != 0) {
    fail(where, "compression method " + std::to_string(h.compression) + ": only method 0 (deflate) is defined");
  }
  if (h.filter != 0) {
    fail(where, "filter method " + std::to_string(h.filter) + ": only method 0 (adaptive filtering) is defined");
  }
  if (h.interlace == 1) fail(where, "interlaced (Adam7): only non-interlaced PNGs are read");
  if (h.interlace != 0) {
    fail(where, "interlace method " + std::to_string(h.interlace) + " is neither 0 (none) nor 1 (Adam7)");
  }
  return h;
}

std::vector<std::uint8_t> parse_palette(const Chunk& plte, std::uint8_t color_type, const std::string& where) {
  if (color_type == kColorGray || color_type == kColorGrayAlpha) {
    fail(where, plte.name_at() + ": a palette in an image of " + describe_color_type(color_type) +
                    ", which has none (PNG spec §11.2.3)");
  }
  const std::size_t n = plte.data.size();
  if (n == 0 || n % 3 != 0 || n > 256 * 3) {
    fail(where, plte.name_at() + ": " + std::to_string(n) + " bytes are not 1..256 RGB entries");
  }
  return {plte.data.begin(), plte.data.end()};
}

// The chunks that matter, in the order the spec requires.
struct Parts {
  Header header;
  std::vector<std::uint8_t> palette;
  std::vector<std::uint8_t> idat;  // all IDAT chunks' data, concatenated
};

Parts read_parts(std::span<const std::uint8_t> file, const std::string& where) {
  if (file.size() < kSignature.size() || !std::equal(kSignature.begin(), kSignature.end(), file.begin())) {
    fail(where, "not a PNG file: it does not start with the 8-byte PNG signature");
  }
  Parts parts;
  bool seen_plte = false, seen_idat = false, seen_iend = false;
  std::size_t at = kSignature.size();
  while (at < file.size() && !seen_iend) {
    const Chunk chunk = read_chunk(file, at, where);
    const bool first = at == kSignature.size();
    if (first != chunk.is("IHDR")) {
      fail(where,
           first ? "the first chunk is " + chunk.type + ", not IHDR" : "a second IHDR, at byte " + std::to_string(at));
    }
    if (chunk.is("IHDR")) {
      parts.header = parse_header(chunk, where);
    } else if (chunk.is("PLTE")) {
      if (seen_plte) fail(where, "a second PLTE, " + chunk.name_at());
      if (seen_idat) fail(where, chunk.name_at() + " comes after IDAT (a palette must precede the image data)");
      parts.palette = parse_palette(chunk, parts.header.color_type, where);
      seen_plte = true;
    } else if (chunk.is("IDAT")) {
      parts.idat.insert(parts.idat.end(), chunk.data.begin(), chunk.data.end());
      seen_idat = true;
    } else if (chunk.is("IEND")) {
      if (!chunk.data.empty())
        fail(where, chunk.name_at() + ": " + std::to_string(chunk.data.size()) + " data bytes, not 0");
      seen_iend = true;
    } else if (chunk.is_critical()) {
      fail(where, chunk.name_at() + " is critical (uppercase first letter) and unknown to this decoder");
    }
    at = chunk.end();
  }
  if (!seen_iend) fail(where, "truncated: the file ends after " + std::to_string(at) + " bytes without an IEND chunk");
  if (at != file.size()) {
    fail(where, byte_count(file.size() - at) + " after the IEND chunk, which must be the last");
  }
  if (!seen_idat) fail(where, "no IDAT chunk: the file holds no image data");
  if (parts.header.color_type == kColorPalette && !seen_plte) {
    fail(where, describe_color_type(kColorPalette) + " without a PLTE chunk");
  }
  return parts;
}

// The scanlines: one filter byte then `row_bytes` bytes, `rows` times.
struct ScanlineShape {
  std::size_t rows = 0, row_bytes = 0;
  std::size_t line_bytes() const { return row_bytes + 1; }
  std::size_t total() const { return rows * line_bytes(); }
  std::string describe() const {
    return std::to_string(rows) + " rows of 1 + " + std::to_string(row_bytes) + " bytes need " +
           std::to_string(total()) + " bytes";
  }
};

// Points zlib at the next stretch of `out`, growing it (doubling, up to `cap`) when full:
// memory follows the data inflated, not a header's claim. False when `out` is at `cap`.
bool make_room(z_stream& z, std::vector<std::uint8_t>& out, std::size_t cap) {
  const std::size_t produced = z.total_out;
  if (produced == out.size()) {
    if (out.size() == cap) return false;
    out.resize(std::min(cap, std::max<std::size_t>(out.size() * 2, 1 << 16)));
  }
  z.next_out = out.data() + produced;
  z.avail_out = static_cast<uInt>(std::min<std::size_t>(out.size() - produced, UINT_MAX));
  return true;
}

// Inflates the IDAT stream, requiring exactly `shape.total()` bytes and nothing after the
// stream's end. zlib checks the Adler-32.
std::vector<std::uint8_t> inflate_scanlines(std::span<const std::uint8_t> idat, const ScanlineShape& shape,
                                            const std::string& where) {
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw std::runtime_error("read_png: inflateInit failed");
  struct Ender {
    z_stream* z;
    ~Ender() { inflateEnd(z); }
  } ender{&z};
  const std::size_t cap = shape.total() + 1;  // one byte more than needed shows data that is too long
  std::vector<std::uint8_t> out;
  std::size_t fed = 0;
  bool ended = false, cut_off = false;
  while (!ended && !cut_off) {
    if (z.avail_in == 0 && fed < idat.size()) {
      const std::size_t piece = std::min<std::size_t>(idat.size() - fed, UINT_MAX);
      z.next_in = const_cast<Bytef*>(idat.data() + fed);
      z.avail_in = static_cast<uInt>(piece);
      fed += piece;
    }
    if (z.avail_out == 0 && !make_room(z, out, cap)) break;
    const int rc = inflate(&z, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) {
      ended = true;
    } else if (rc == Z_BUF_ERROR) {  // no progress: out of input (output room is made above)
      cut_off = z.avail_in == 0 && fed == idat.size();
    } else if (rc == Z_DATA_ERROR || rc == Z_NEED_DICT) {
      fail(where,
           "the IDAT data is not a valid zlib stream (zlib: " + std::string(z.msg ? z.msg : "preset dictionary") + ")");
    } else if (rc == Z_MEM_ERROR) {
      throw std::bad_alloc();
    } else if (rc != Z_OK) {
      throw std::runtime_error("read_png: inflate returned " + std::to_string(rc));
    }
  }
  const std::size_t produced = z.total_out;
  if (produced > shape.total()) fail(where, "the inflated IDAT data is too long: " + shape.describe());
  if (cut_off) {
    fail(where, "truncated: the zlib stream in IDAT is cut off after inflating " + std::to_string(produced) +
                    " bytes; " + shape.describe());
  }
  if (z.avail_in > 0 || fed < idat.size()) {
    fail(where, byte_count(z.avail_in + (idat.size() - fed)) + " in IDAT after the end of the zlib stream");
  }
  if (produced < shape.total()) {
    fail(where, "the inflated IDAT data is " + std::to_string(produced) + " bytes, " +
                    std::to_string(shape.total() - produced) + " short: " + shape.describe());
  }
  out.resize(produced);
  return out;
}

// PNG spec §9.4: the one of a (left), b (up), c (up-left) nearest a + b - c; ties go to
// a, then b.
int paeth_predictor(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  if (pb <= pc) return b;
  return c;
}

// Reconstructs one row (§9.2): a is the byte `bpp` to the left, b the one above, c the one
// above `a`; each 0 where it would lie outside the image. `prior` is null on the first row.
void unfilter_row(std::uint8_t filter, const std::uint8_t* filtered, const std::uint8_t* prior, std::size_t row_bytes,
                  std::size_t bpp, std::uint8_t* row) {
  for (std::size_t i = 0; i < row_bytes; ++i) {
    const int a = i >= bpp ? row[i - bpp] : 0;
    const int b = prior != nullptr ? prior[i] : 0;
    const int c = prior != nullptr && i >= bpp ? prior[i - bpp] : 0;
    int predicted = 0;
    switch (filter) {
      case 1: predicted = a; break;
      case 2: predicted = b; break;
      case 3: predicted = (a + b) / 2; break;
      case 4: predicted = paeth_predictor(a, b, c); break;
      default: break;  // 0, None
    }
    row[i] = static_cast<std::uint8_t>(filtered[i] + predicted);
  }
}

std::vector<std::uint8_t> unfilter(const std::vector<std::uint8_t>& lines, const ScanlineShape& shape, std::size_t bpp,
                                   const std::string& where) {
  std::vector<std::uint8_t> samples(shape.rows * shape.row_bytes);
  for (std::size_t r = 0; r < shape.rows; ++r) {
    const std::uint8_t* line = lines.data() + r * shape.line_bytes();
    if (line[0] > 4) {
      fail(where, "row " + std::to_string(r) + ": filter type " + std::to_string(line[0]) +
                      " is not one of 0..4 (None, Sub, Up, Average, Paeth)");
    }
    std::uint8_t* row = samples.data() + r * shape.row_bytes;
    const std::uint8_t* prior = r > 0 ? row - shape.row_bytes : nullptr;
    unfilter_row(line[0], line + 1, prior, shape.row_bytes, bpp, row);
  }
  return samples;
}

void check_palette_indices(const DecodedPng& png, const std::string& where) {
  const std::size_t entries = png.palette.size() / 3;
  for (std::size_t i = 0; i < png.samples.size(); ++i) {
    if (png.samples[i] >= entries) {
      fail(where, "pixel at row " + std::to_string(i / png.cols) + ", column " + std::to_string(i % png.cols) +
                      ": palette index " + std::to_string(png.samples[i]) + ", but PLTE has " +
                      std::to_string(entries) + " entries");
    }
  }
}

}  // namespace

std::string describe_color_type(std::uint8_t color_type) {
  const char* name = "unknown";
  switch (color_type) {
    case kColorGray: name = "grey"; break;
    case kColorRgb: name = "RGB"; break;
    case kColorPalette: name = "palette"; break;
    case kColorGrayAlpha: name = "grey + alpha"; break;
    case kColorRgba: name = "RGBA"; break;
    default: break;
  }
  return "colour type " + std::to_string(color_type) + " (" + name + ")";
}

DecodedPng decode_png(std::span<const std::uint8_t> file, const std::string& where) {
  const Parts parts = read_parts(file, where);
  DecodedPng png;
  png.rows = static_cast<int>(parts.header.height);
  png.cols = static_cast<int>(parts.header.width);
  png.color_type = parts.header.color_type;
  png.channels = channels_of(png.color_type);
  const ScanlineShape shape{parts.header.height, std::size_t{parts.header.width} * png.channels};
  if (shape.rows > (std::numeric_limits<std::size_t>::max() - 1) / shape.line_bytes()) {
    fail(where, "an image of " + std::to_string(png.cols) + " x " + std::to_string(png.rows) + " is too large");
  }
  const std::vector<std::uint8_t> lines = inflate_scanlines(parts.idat, shape, where);
  png.samples = unfilter(lines, shape, png.channels, where);
  png.palette = parts.palette;
  if (png.color_type == kColorPalette) check_palette_indices(png, where);
  return png;
}

}  // namespace covernet::raster::detail
