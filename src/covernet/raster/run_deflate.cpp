#include "covernet/raster/detail/run_deflate.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>

namespace covernet::raster::detail {

namespace {

// RFC 1951 §3.2.5: length symbols 257..285 and distance codes 0..29, base and extra bits.
constexpr std::array<std::uint16_t, 29> kLengthBase = {3,  4,  5,  6,  7,  8,  9,  10,  11,  13,  15,  17,  19,  23, 27,
                                                       31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
constexpr std::array<std::uint8_t, 29> kLengthExtra = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                                       2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr std::array<std::uint16_t, 30> kDistanceBase = {1,    2,    3,    4,    5,    7,     9,     13,    17,    25,
                                                         33,   49,   65,   97,   129,  193,   257,   385,   513,   769,
                                                         1025, 1537, 2049, 3073, 4097, 6145,  8193,  12289, 16385, 24577};
constexpr std::size_t kMinMatch = 3, kMaxMatch = 258, kMaxDistance = 32768;

// A Huffman code and its length, bit-reversed: deflate packs Huffman codes from their
// most significant bit but everything else from the least.
struct Code {
  std::uint32_t bits = 0;
  int length = 0;
};

constexpr std::uint32_t reversed(std::uint32_t code, int length) {
  std::uint32_t r = 0;
  for (int i = 0; i < length; ++i) r |= ((code >> i) & 1u) << (length - 1 - i);
  return r;
}

// §3.2.6, the fixed literal/length code.
constexpr Code fixed_literal_code(int symbol) {
  if (symbol < 144) return {reversed(0x30 + symbol, 8), 8};
  if (symbol < 256) return {reversed(0x190 + symbol - 144, 9), 9};
  if (symbol < 280) return {reversed(symbol - 256, 7), 7};
  return {reversed(0xC0 + symbol - 280, 8), 8};
}

// Length 3..258 as one code: the symbol's Huffman code followed by its extra bits.
struct LengthCodes {
  std::array<Code, kMaxMatch + 1> by_length{};
  std::array<Code, 286> literal{};
  LengthCodes() {
    for (int s = 0; s < 286; ++s) literal[s] = fixed_literal_code(s);
    for (std::size_t len = kMinMatch; len <= kMaxMatch; ++len) {
      int i = 28;
      while (kLengthBase[i] > len) --i;
      const Code symbol = literal[257 + i];
      by_length[len] = {symbol.bits | (static_cast<std::uint32_t>(len - kLengthBase[i]) << symbol.length),
                        symbol.length + kLengthExtra[i]};
    }
  }
};

// A distance as one code: 5 fixed bits, then the extra bits.
Code distance_code(std::size_t distance) {
  int i = 29;
  while (kDistanceBase[i] > distance) --i;
  const int extra = i < 4 ? 0 : i / 2 - 1;
  return {reversed(static_cast<std::uint32_t>(i), 5) | (static_cast<std::uint32_t>(distance - kDistanceBase[i]) << 5),
          5 + extra};
}

class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void put(std::uint32_t bits, int length) {  // length <= 32
    buffer_ |= static_cast<std::uint64_t>(bits) << count_;
    count_ += length;
    while (count_ >= 8) {
      out_.push_back(static_cast<std::uint8_t>(buffer_));
      buffer_ >>= 8;
      count_ -= 8;
    }
  }
  void put(Code c) { put(c.bits, c.length); }
  void finish() {
    if (count_ > 0) out_.push_back(static_cast<std::uint8_t>(buffer_));
    buffer_ = 0;
    count_ = 0;
  }

 private:
  std::vector<std::uint8_t>& out_;
  std::uint64_t buffer_ = 0;
  int count_ = 0;
};

// How many bytes from `a` equal those from `b` (b < a, so overlapping runs count), at most `limit`.
std::size_t run_length(const std::uint8_t* a, const std::uint8_t* b, std::size_t limit) {
  std::size_t n = 0;
  while (n + 8 <= limit) {
    std::uint64_t x, y;
    std::memcpy(&x, a + n, 8);
    std::memcpy(&y, b + n, 8);
    if (x != y) return n + static_cast<std::size_t>(std::countr_zero(x ^ y)) / 8;  // little-endian host
    n += 8;
  }
  while (n < limit && a[n] == b[n]) ++n;
  return n;
}

}  // namespace

void deflate_runs(std::span<const std::uint8_t> data, std::size_t row_bytes, std::size_t pixel_bytes,
                  std::vector<std::uint8_t>& out) {
  static const LengthCodes codes;
  static_assert(std::endian::native == std::endian::little, "run_length reads words little-endian");
  const bool use_row = row_bytes > 0 && row_bytes <= kMaxDistance;
  const Code row_distance = use_row ? distance_code(row_bytes) : Code{};
  const Code pixel_distance = distance_code(pixel_bytes);
  out.push_back(0x78);  // CMF: deflate, 32 KiB window
  out.push_back(0x01);  // FLG: fastest, (0x7801 % 31 == 0)
  BitWriter bits(out);
  bits.put(1, 1);  // BFINAL: the only block
  bits.put(1, 2);  // BTYPE 01: fixed Huffman codes
  const std::uint8_t* d = data.data();
  const std::size_t n = data.size();
  std::size_t p = 0;
  while (p < n) {
    const std::size_t limit = std::min(kMaxMatch, n - p);
    std::size_t best = 0;
    Code distance;
    if (use_row && p >= row_bytes && limit >= kMinMatch) {
      best = run_length(d + p, d + p - row_bytes, limit);
      distance = row_distance;
    }
    if (best < limit && p >= pixel_bytes && limit >= kMinMatch) {
      const std::size_t left = run_length(d + p, d + p - pixel_bytes, limit);
      if (left > best) {
        best = left;
        distance = pixel_distance;
      }
    }
    if (best >= kMinMatch) {
      bits.put(codes.by_length[best]);
      bits.put(distance);
      p += best;
    } else {
      bits.put(codes.literal[d[p]]);
      ++p;
    }
  }
  bits.put(codes.literal[256]);  // end of block
  bits.finish();
  const auto adler = static_cast<std::uint32_t>(::adler32(::adler32(0L, Z_NULL, 0), d, static_cast<uInt>(n)));
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(adler >> shift));
}

}  // namespace covernet::raster::detail
