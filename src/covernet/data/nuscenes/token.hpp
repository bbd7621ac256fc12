#pragma once
// nuScenes table tokens, stored compactly. A token is 32 hexadecimal digits (128 bits);
// we keep its 16 bytes rather than a 33-byte string so that trainval's ~1.2 M annotations
// (each holding 5 tokens) stay small, and we look tokens up in a sorted index rather
// than a node-based hash map. Map-expansion tokens (UUIDs with dashes) are not Tokens:
// the map keeps them as strings.

#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace covernet::data::nuscenes {

struct Token {
  std::array<std::uint8_t, 16> bytes{};

  // Parses 32 hex digits (either case; written back in lower case, as nuScenes spells
  // them). Returns nullopt for anything else.
  static std::optional<Token> parse(std::string_view text);
  std::string str() const;

  friend auto operator<=>(const Token&, const Token&) = default;
  // Two 8-byte compares: the defaulted one called memcmp, several times per annotation.
  friend bool operator==(const Token& a, const Token& b) {
    std::uint64_t a0, a1, b0, b1;
    std::memcpy(&a0, a.bytes.data(), 8);
    std::memcpy(&a1, a.bytes.data() + 8, 8);
    std::memcpy(&b0, b.bytes.data(), 8);
    std::memcpy(&b1, b.bytes.data() + 8, 8);
    return ((a0 ^ b0) | (a1 ^ b1)) == 0;
  }
};

// The index of a record in its table; kNoRecord for an empty link ("" in prev/next).
using RecordIndex = std::uint32_t;
inline constexpr RecordIndex kNoRecord = 0xFFFFFFFFu;

// Token -> record index for one table: an open-addressing hash table (linear probing,
// load <= 1/2) over a hash of all 16 bytes. ~40 bytes per record and one or two cache misses per
// lookup (a sorted array needed ~20 misses per lookup at trainval's size).
class TokenIndex {
 public:
  TokenIndex() = default;
  // Builds the index of tokens[i] -> i. Returns the position of the first duplicated
  // token (its second occurrence) if there is one, so the caller can name the record.
  std::optional<RecordIndex> build(std::span<const Token> tokens);
  std::optional<RecordIndex> find(const Token& token) const;
  std::size_t size() const { return size_; }

 private:
  struct Entry {
    Token token;
    RecordIndex index = kNoRecord;  // kNoRecord: an empty slot
  };
  std::size_t slot_of(const Token& token) const;
  std::vector<Entry> entries_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
};

}  // namespace covernet::data::nuscenes
