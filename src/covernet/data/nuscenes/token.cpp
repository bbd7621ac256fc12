#include "covernet/data/nuscenes/token.hpp"

#include <array>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "covernet/data/nuscenes/detail/memory_hints.hpp"

namespace covernet::data::nuscenes {

namespace {
// Hex digit -> value, anything else -> 0xFF. A lookup per digit: the branchy version was
// a tenth of trainval's load (five tokens per annotation).
[[maybe_unused]] constexpr std::array<std::uint8_t, 256> kHexValue = [] {
  std::array<std::uint8_t, 256> t{};
  t.fill(0xFF);
  for (int c = 0; c < 10; ++c) t['0' + c] = static_cast<std::uint8_t>(c);
  for (int c = 0; c < 6; ++c) t['a' + c] = t['A' + c] = static_cast<std::uint8_t>(10 + c);
  return t;
}();
}  // namespace

std::optional<Token> Token::parse(std::string_view text) {
  if (text.size() != 32) return std::nullopt;
  Token t;
#if defined(__SSE2__)
  // Sixteen digits at a time (SSE2, every x86-64): five tokens per annotation made the
  // table-lookup loop below 6% of trainval's load.
  const auto* in = reinterpret_cast<const __m128i*>(text.data());
  __m128i halves[2];
  for (int h = 0; h < 2; ++h) {
    const __m128i c = _mm_loadu_si128(in + h);
    // Signed compares: bytes >= 0x80 are negative, below every range, hence refused.
    const auto in_range = [&c](char lo, char hi) {
      return _mm_and_si128(_mm_cmpgt_epi8(c, _mm_set1_epi8(static_cast<char>(lo - 1))),
                           _mm_cmplt_epi8(c, _mm_set1_epi8(static_cast<char>(hi + 1))));
    };
    const __m128i digit = in_range('0', '9');
    const __m128i lower = _mm_or_si128(c, _mm_set1_epi8(0x20));  // 'A'-'F' -> 'a'-'f'
    const __m128i letter = _mm_and_si128(_mm_cmpgt_epi8(lower, _mm_set1_epi8('a' - 1)),
                                         _mm_cmplt_epi8(lower, _mm_set1_epi8('f' + 1)));
    if (_mm_movemask_epi8(_mm_or_si128(digit, letter)) != 0xFFFF) return std::nullopt;
    // '0'-'9' -> 0-9 and 'a'-'f' -> 10-15: the low nibble, plus 9 for a letter.
    const __m128i value = _mm_add_epi8(_mm_and_si128(c, _mm_set1_epi8(0x0F)),
                                       _mm_and_si128(letter, _mm_set1_epi8(9)));
    // Each 16-bit lane holds a digit pair (high digit in its low byte): high << 4 | low.
    const __m128i pairs = _mm_or_si128(_mm_slli_epi16(value, 4), _mm_srli_epi16(value, 8));
    halves[h] = _mm_and_si128(pairs, _mm_set1_epi16(0x00FF));
  }
  _mm_storeu_si128(reinterpret_cast<__m128i*>(t.bytes.data()), _mm_packus_epi16(halves[0], halves[1]));
#else
  // An early exit per byte (always predicted) rather than one test at the end, which
  // GCC 12 vectorized into slower code that spilled every byte to the stack.
  for (std::size_t i = 0; i < 16; ++i) {
    const std::uint8_t hi = kHexValue[static_cast<unsigned char>(text[2 * i])];
    const std::uint8_t lo = kHexValue[static_cast<unsigned char>(text[2 * i + 1])];
    if ((hi | lo) & 0xF0) return std::nullopt;
    t.bytes[i] = static_cast<std::uint8_t>((hi << 4) | lo);
  }
#endif
  return t;
}

std::string Token::str() const {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(32, '0');
  for (std::size_t i = 0; i < 16; ++i) {
    s[2 * i] = kDigits[bytes[i] >> 4];
    s[2 * i + 1] = kDigits[bytes[i] & 15];
  }
  return s;
}

namespace {
// MurmurHash3's 64-bit finalizer: every input bit reaches every output bit (a bare
// multiply only carries low bits upward, which made structured tokens collide).
std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}
}  // namespace

std::size_t TokenIndex::slot_of(const Token& token) const {
  // Tokens are usually random, but stand-ins and generated worlds may be counters:
  // hash all 16 bytes.
  std::uint64_t a = 0, b = 0;
  std::memcpy(&a, token.bytes.data(), sizeof a);
  std::memcpy(&b, token.bytes.data() + 8, sizeof b);
  return static_cast<std::size_t>(mix(a ^ mix(b + 0x9E3779B97F4A7C15ull))) & mask_;
}

std::optional<RecordIndex> TokenIndex::build(std::span<const Token> tokens) {
  std::size_t capacity = 16;
  while (capacity < 2 * tokens.size()) capacity *= 2;
  entries_.clear();
  entries_.shrink_to_fit();
  entries_.reserve(capacity);
  detail::advise_huge_pages(entries_.data(), capacity * sizeof(Entry));  // trainval's: 84 MB
  entries_.assign(capacity, Entry{});
  mask_ = capacity - 1;
  size_ = 0;
  // The slots a few tokens ahead are fetched while this one is placed: at trainval's
  // size the table is 84 MB and each insert would otherwise wait on a cache miss.
  constexpr std::size_t kAhead = 8;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if (i + kAhead < tokens.size()) __builtin_prefetch(&entries_[slot_of(tokens[i + kAhead])], 1);
    for (std::size_t s = slot_of(tokens[i]);; s = (s + 1) & mask_) {
      Entry& e = entries_[s];
      if (e.index == kNoRecord) {
        e = {tokens[i], static_cast<RecordIndex>(i)};
        ++size_;
        break;
      }
      if (e.token == tokens[i]) return static_cast<RecordIndex>(i);
    }
  }
  return std::nullopt;
}

std::optional<RecordIndex> TokenIndex::find(const Token& token) const {
  if (entries_.empty()) return std::nullopt;
  for (std::size_t s = slot_of(token);; s = (s + 1) & mask_) {
    const Entry& e = entries_[s];
    if (e.index == kNoRecord) return std::nullopt;
    if (e.token == token) return e.index;
  }
}

}  // namespace covernet::data::nuscenes
