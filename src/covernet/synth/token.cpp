#include "covernet/synth/detail/token.hpp"

#include "covernet/core/random.hpp"

namespace covernet::synth {

namespace {

// FNV-1a: a fixed, platform-independent hash of the table name.
std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

void append_hex(std::string& out, std::uint64_t v) {
  static constexpr char kDigits[] = "0123456789abcdef";
  for (int shift = 60; shift >= 0; shift -= 4) out.push_back(kDigits[(v >> shift) & 0xF]);
}

}  // namespace

std::string make_token(std::uint64_t seed, std::string_view table, std::uint64_t index) {
  const std::uint64_t base = mix64(seed ^ mix64(fnv1a(table)));
  const std::uint64_t hi = mix64(base + index);  // bijective in index for a fixed base
  const std::uint64_t lo = mix64(hi ^ 0x6a09e667f3bcc909ULL);
  std::string token;
  token.reserve(32);
  append_hex(token, hi);
  append_hex(token, lo);
  return token;
}

}  // namespace covernet::synth
