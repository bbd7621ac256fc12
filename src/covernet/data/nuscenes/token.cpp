#include "covernet/data/nuscenes/token.hpp"

#include <array>
#include <cstring>

namespace covernet::data::nuscenes {

namespace {
// Hex digit -> value, anything else -> 0xFF. A lookup per digit: the branchy version was
// a tenth of trainval's load (five tokens per annotation).
constexpr std::array<std::uint8_t, 256> kHexValue = [] {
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
  // An early exit per byte (always predicted) rather than one test at the end, which
  // GCC 12 vectorized into slower code that spilled every byte to the stack.
  for (std::size_t i = 0; i < 16; ++i) {
    const std::uint8_t hi = kHexValue[static_cast<unsigned char>(text[2 * i])];
    const std::uint8_t lo = kHexValue[static_cast<unsigned char>(text[2 * i + 1])];
    if ((hi | lo) & 0xF0) return std::nullopt;
    t.bytes[i] = static_cast<std::uint8_t>((hi << 4) | lo);
  }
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
  entries_.assign(capacity, Entry{});
  mask_ = capacity - 1;
  size_ = 0;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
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
