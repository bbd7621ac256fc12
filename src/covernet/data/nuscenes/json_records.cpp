#include "covernet/data/nuscenes/detail/json_records.hpp"

#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <utility>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/detail/mapped_file.hpp"

namespace covernet::data::nuscenes {

using Kind = FieldValue::Kind;

const FieldValue* FlatRecord::find(std::string_view key) const {
  // The first byte before the whole name: most names of a record differ there. Then a
  // byte loop rather than memcmp: names are short, and the call was 3% of the load.
  for (std::size_t i = 0; i < used_; ++i) {
    const std::string& name = fields_[i].name;
    if (name.size() != key.size() || (!key.empty() && name[0] != key[0])) continue;
    std::size_t k = 1;
    while (k < key.size() && name[k] == key[k]) ++k;
    if (k >= key.size()) return &fields_[i].value;
  }
  return nullptr;
}

std::string FlatRecord::where() const {
  std::string w = table_ + " record " + std::to_string(index_);
  if (const FieldValue* t = find("token"); t && t->kind == Kind::kString) {
    w += " (token " + t->text + ")";
  }
  return located(file_, w);
}

void FlatRecord::fail(std::string_view key, const std::string& problem) const {
  throw InputError(located(where(), "field '" + std::string(key) + "' " + problem));
}

const FieldValue& FlatRecord::require(std::string_view key) const {
  const FieldValue* v = find(key);
  if (!v) fail(key, "is missing");
  return *v;
}

Token FlatRecord::token(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kString) fail(key, "is not a string");
  const auto t = Token::parse(v.text);
  if (!t) fail(key, "'" + v.text + "' is not a token of 32 hex digits");
  return *t;
}

std::optional<Token> FlatRecord::link(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind == Kind::kNull || (v.kind == Kind::kString && v.text.empty())) return std::nullopt;
  return token(key);
}

std::string FlatRecord::text(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kString) fail(key, "is not a string");
  return v.text;
}

std::string FlatRecord::text_or(std::string_view key, std::string fallback) const {
  const FieldValue* v = find(key);
  if (!v || v->kind == Kind::kNull) return fallback;
  return text(key);
}

double FlatRecord::number(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kNumber) fail(key, "is not a number");
  if (!std::isfinite(v.number)) fail(key, "is not finite");
  return v.number;
}

std::int64_t FlatRecord::integer(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kNumber || !v.is_integer) fail(key, "is not an integer");
  return v.integer;
}

std::vector<double> FlatRecord::numbers(std::string_view key, std::size_t size) const {
  const std::span<const double> v = number_span(key, size);
  return {v.begin(), v.end()};
}

std::span<const double> FlatRecord::number_span(std::string_view key, std::size_t size) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kArray || v.array_other || v.numbers.size() != v.array_size) {
    fail(key, "is not an array of numbers");
  }
  if (v.numbers.size() != size) {
    fail(key, "has " + std::to_string(v.numbers.size()) + " numbers, expected " +
                  std::to_string(size));
  }
  for (double x : v.numbers) {
    if (!std::isfinite(x)) fail(key, "holds a non-finite number");
  }
  return v.numbers;
}

std::vector<std::string> FlatRecord::strings(std::string_view key) const {
  const FieldValue& v = require(key);
  if (v.kind != Kind::kArray || v.array_other || v.strings.size() != v.array_size) {
    fail(key, "is not an array of strings");
  }
  return v.strings;
}

namespace {

bool is_ws(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

// The bytes that end a plain run inside a string: the closing quote, an escape and the
// control characters JSON forbids there.
constexpr std::array<bool, 256> kStringStop = [] {
  std::array<bool, 256> t{};
  for (int c = 0; c < 0x20; ++c) t[c] = true;
  t['"'] = t['\\'] = true;
  return t;
}();

// The first stop byte in [q, end), or end. Strings are most of a table's bytes (32-digit
// tokens, member names), so eight bytes are tested at a time: a word holds a stop byte
// iff one of its bytes is < 0x20, or is '"' or '\\' (a zero after XOR with the repeated
// byte). The usual bit tricks, exact here: a borrow only starts at a stop byte, and bytes
// >= 0x80 (UTF-8) are masked by ~w. Then the byte loop finds which byte it was.
const char* skip_plain(const char* q, const char* end) {
  constexpr std::uint64_t kOnes = 0x0101010101010101ull, kHigh = 0x8080808080808080ull;
  while (end - q >= 8) {
    std::uint64_t w;
    std::memcpy(&w, q, 8);
    const std::uint64_t quote = w ^ (kOnes * '"'), slash = w ^ (kOnes * '\\');
    const std::uint64_t hit = ((w - kOnes * 0x20) | (quote - kOnes) | (slash - kOnes)) & ~w & kHigh;
    if (hit) break;
    q += 8;
  }
  while (q < end && !kStringStop[static_cast<unsigned char>(*q)]) ++q;
  return q;
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

// 10^0 .. 10^22, each exact as a double (10^22 < 2^53 * 2^22 and 5^22 < 2^53).
constexpr std::array<double, 23> kPowersOfTen = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// Whether p[0..8) are eight ASCII digits, and if so their value (p[0] the most
// significant) in `value`: SWAR, as in simdjson's parse_eight_digits_unrolled.
bool eight_digits(const char* p, std::uint64_t& value) {
  std::uint64_t w;
  std::memcpy(&w, p, 8);
  if constexpr (std::endian::native != std::endian::little) {
    w = __builtin_bswap64(w);
  }
  // Each byte in 0x30..0x39: high nibble 3, and adding 6 does not carry into it.
  if ((w & 0xF0F0F0F0F0F0F0F0ull) != 0x3030303030303030ull ||
      ((w + 0x0606060606060606ull) & 0xF0F0F0F0F0F0F0F0ull) != 0x3030303030303030ull) {
    return false;
  }
  w -= 0x3030303030303030ull;
  w = (w * 10) + (w >> 8);  // pairs of digits, in every other byte
  value = (((w & 0x000000FF000000FFull) * 0x000F424000000064ull) +
           (((w >> 16) & 0x000000FF000000FFull) * 0x0000271000000001ull)) >> 32;
  return true;
}

constexpr int kMaxDepth = 256;  // nesting inside a record; deeper is refused, not recursed

// How far the scan moves between calls of its `scanned` hook (MappedFile::release):
// rarely enough to cost nothing, often enough to keep only a few MB of the file resident.
constexpr std::size_t kScannedStepBytes = std::size_t{4} << 20;

}  // namespace

// The scanner: a top-level array of objects, each object's members read into the
// reused FlatRecord slots. It reads the whole array (run), or one of two pieces of it
// split at a record boundary (run_head, run_tail).
class RecordScanner {
 public:
  using Scanned = std::function<void(std::size_t, std::size_t)>;
  // `scanned(from, to)`, if set, is told now and then that the bytes [from, to) will
  // not be read again. `abandon`, if set and raised, makes the scan stop at the next
  // record (run_head and run_tail then return false).
  RecordScanner(std::string_view bytes, const std::filesystem::path& path, const std::string& table,
                const std::function<void(const FlatRecord&)>& on_record, Scanned scanned = {},
                const std::atomic<bool>* abandon = nullptr)
      : begin_(bytes.data()), p_(bytes.data()), end_(bytes.data() + bytes.size()), on_record_(on_record),
        scanned_(std::move(scanned)), abandon_(abandon) {
    record_.file_ = path.string();
    record_.table_ = table;
  }

  void run() {
    if (open_array()) records(kNoStop);
    close_file();
  }

  // From the top of the file up to byte `stop`, which must be the '{' of a record: true
  // if the scan reached it exactly between two records, false if it did not (the split
  // was inside a string or a nested value, or past the array) or was abandoned.
  bool run_head(std::size_t stop) { return open_array() && records(stop) == End::kStop; }

  // From byte `start`, the '{' of a record, to the end of the file; record indices count
  // from there.
  bool run_tail(std::size_t start) {
    p_ = begin_ + start;
    released_ = next_scanned_ = start;
    next_scanned_ += kScannedStepBytes;
    if (records(kNoStop) != End::kArray) return false;
    close_file();
    return true;
  }

 private:
  static constexpr std::size_t kNoStop = static_cast<std::size_t>(-1);
  enum class End { kArray, kStop, kMissed };

  std::size_t offset() const { return static_cast<std::size_t>(p_ - begin_); }

  // Reads up to the first record; false for an empty array (its ']' read).
  bool open_array() {
    ws();
    if (p_ == end_) syntax("the file is empty");
    if (*p_ != '[') {
      throw InputError(located(record_.file_, "expected a JSON array of " + record_.table_ +
                                                  " records at the top level, found " + kind_at()));
    }
    ++p_;
    ws();
    if (peek() == ']') {
      ++p_;
      return false;
    }
    return true;
  }

  // Records until the array's ']' (kArray), or until byte `stop` between two records
  // (kStop; kMissed if the scan passes it, or ends the array, without landing on it).
  End records(std::size_t stop) {
    for (;;) {
      ws();
      if (peek() != '{') {
        if (p_ == end_) syntax("unexpected end of file (truncated?)");
        throw InputError(located(record_.file_, record_.table_ + " record " +
                                                    std::to_string(record_.index_) + " is " + kind_at() +
                                                    ", expected an object"));
      }
      read_record();
      on_record_(record_);
      ++record_.index_;
      if (scanned_ && offset() >= next_scanned_) {
        scanned_(released_, offset());
        released_ = offset();
        next_scanned_ = offset() + kScannedStepBytes;
      }
      if (abandon_ && abandon_->load(std::memory_order_relaxed)) return End::kMissed;
      ws();
      const char c = next("',' or ']' after a record");
      if (c == ']') return stop == kNoStop ? End::kArray : End::kMissed;
      if (c != ',') syntax("expected ',' or ']' after a record");
      if (stop != kNoStop) {
        ws();
        if (offset() >= stop) return offset() == stop ? End::kStop : End::kMissed;
      }
    }
  }

  void close_file() {
    ws();
    if (p_ != end_) syntax("unexpected characters after the top-level array");
  }

  char peek() const { return p_ < end_ ? *p_ : '\0'; }
  char next(const char* expected) {
    if (p_ >= end_) syntax(std::string("unexpected end of file (truncated?) where ") + expected + " was due");
    return *p_++;
  }
  void ws() {
    while (p_ < end_ && is_ws(*p_)) ++p_;
  }
  std::string kind_at() const {
    switch (peek()) {
      case '{': return "an object";
      case '[': return "an array";
      case '"': return "a string";
      case '\0': return "nothing";
      default: return "a scalar";
    }
  }
  [[noreturn]] void syntax(const std::string& what) const {
    throw InputError(located(record_.file_, "malformed JSON near byte " + std::to_string(p_ - begin_) +
                                                " (in " + record_.table_ + " record " +
                                                std::to_string(record_.index_) + "): " + what));
  }

  void read_record() {
    ++p_;  // '{'
    record_.used_ = 0;
    ws();
    if (peek() == '}') {
      ++p_;
      return;
    }
    for (;;) {
      ws();
      if (peek() != '"') syntax("expected a member name");
      if (record_.used_ == record_.fields_.size()) record_.fields_.emplace_back();
      auto& slot = record_.fields_[record_.used_++];
      read_name(slot);
      ws();
      if (next("':'") != ':') syntax("expected ':' after a member name");
      ws();
      read_field(slot.value);
      ws();
      const char c = next("',' or '}'");
      if (c == '}') return;
      if (c != ',') syntax("expected ',' or '}' in a record");
    }
  }

  // Member names repeat record after record in the same slots: when the slot's name was
  // read without escapes (so its bytes are the file's) and the file repeats it, it is
  // compared in place rather than decoded and copied again.
  void read_name(FlatRecord::Field& slot) {
    const std::size_t n = slot.name.size();
    if (slot.name_is_raw && n > 0 && static_cast<std::size_t>(end_ - p_) > n + 1 && p_[n + 1] == '"') {
      // A byte loop: names are short, and a memcmp call each was 8% of the load.
      std::size_t k = 0;
      while (k < n && p_[1 + k] == slot.name[k]) ++k;
      if (k == n) {
        p_ += n + 2;
        return;
      }
    }
    slot.name_is_raw = read_string(slot.name);
  }

  void read_field(FieldValue& v) {
    const char c = peek();
    if (c == '"') {
      v.kind = FieldValue::Kind::kString;
      read_string(v.text);
    } else if (c == '[') {
      read_array(v);
    } else if (c == '{') {
      v.kind = FieldValue::Kind::kOther;
      skip_value(1);
    } else if (c == 't' || c == 'f' || c == 'n') {
      const int lit = read_literal();
      v.kind = lit == 2 ? FieldValue::Kind::kNull : FieldValue::Kind::kBool;
      v.boolean = lit == 1;
    } else {
      v.kind = FieldValue::Kind::kNumber;
      read_number(v.number, v.integer, v.is_integer);
    }
  }

  void read_array(FieldValue& v) {
    ++p_;  // '['
    v.kind = FieldValue::Kind::kArray;
    v.numbers.clear();
    v.strings.clear();
    v.array_size = 0;
    v.array_other = false;
    ws();
    if (peek() == ']') {
      ++p_;
      return;
    }
    for (;;) {
      ws();
      const char c = peek();
      ++v.array_size;
      if (c == '"') {
        read_string(v.strings.emplace_back());
      } else if (c == '-' || (c >= '0' && c <= '9')) {
        double d;
        std::int64_t i;
        bool is_int;
        read_number(d, i, is_int);
        v.numbers.push_back(d);
      } else {
        v.array_other = true;
        skip_value(1);
      }
      ws();
      const char e = next("',' or ']'");
      if (e == ']') return;
      if (e != ',') syntax("expected ',' or ']' in an array");
    }
  }

  // 0 false, 1 true, 2 null.
  int read_literal() {
    const auto rest = static_cast<std::size_t>(end_ - p_);
    if (rest >= 4 && std::string_view(p_, 4) == "true") { p_ += 4; return 1; }
    if (rest >= 5 && std::string_view(p_, 5) == "false") { p_ += 5; return 0; }
    if (rest >= 4 && std::string_view(p_, 4) == "null") { p_ += 4; return 2; }
    syntax(p_ == end_ ? "unexpected end of file (truncated?)" : "invalid literal");
  }

  void read_number(double& d, std::int64_t& i, bool& is_int) {
    const char* start = p_;
    const bool negative = peek() == '-';
    if (negative) ++p_;
    // The digits' value as they go by (exact while there are at most 19 of them), for
    // the fast paths below.
    std::uint64_t mantissa = 0;
    int digits = 0, fraction_digits = 0;
    const auto take_digits = [&] {
      const char* from = p_;
      // Eight digits at a time while there are eight (the 16-digit quaternion components):
      // the same value modulo 2^64 as digit by digit, which is all the fast paths use.
      std::uint64_t eight;
      while (end_ - p_ >= 8 && eight_digits(p_, eight)) {
        mantissa = mantissa * 100000000u + eight;
        p_ += 8;
      }
      for (; p_ < end_ && *p_ >= '0' && *p_ <= '9'; ++p_) mantissa = mantissa * 10 + static_cast<unsigned>(*p_ - '0');
      return static_cast<int>(p_ - from);
    };
    if (peek() == '0') {
      ++p_;
      digits = 1;
    } else if (peek() >= '1' && peek() <= '9') {
      digits = take_digits();
    } else {
      syntax(p_ == end_ ? "unexpected end of file (truncated?)" : "invalid value");
    }
    is_int = true;
    bool exponent = false;
    if (peek() == '.') {
      is_int = false;
      ++p_;
      if (!(peek() >= '0' && peek() <= '9')) syntax("a digit must follow '.'");
      fraction_digits = take_digits();
      digits += fraction_digits;
    }
    if (peek() == 'e' || peek() == 'E') {
      is_int = false;
      exponent = true;
      ++p_;
      if (peek() == '+' || peek() == '-') ++p_;
      if (!(peek() >= '0' && peek() <= '9')) syntax("a digit must follow the exponent");
      while (p_ < end_ && *p_ >= '0' && *p_ <= '9') ++p_;
    }
    if (is_int && digits <= 18) {  // < 10^18: fits an int64 either sign
      i = negative ? -static_cast<std::int64_t>(mantissa) : static_cast<std::int64_t>(mantissa);
      d = static_cast<double>(i);
      return;
    }
    // Clinger's fast path: a mantissa below 2^53 and a power of ten up to 10^22 are both
    // exact doubles, so their quotient rounded once by the division is the correctly
    // rounded value, as from_chars would give. Covers most of nuScenes' coordinates and
    // sizes; the 16-17 digit quaternion components mostly take from_chars.
    if (!is_int && !exponent && digits <= 19 && mantissa <= (std::uint64_t{1} << 53) && fraction_digits <= 22) {
      d = static_cast<double>(mantissa) / kPowersOfTen[static_cast<std::size_t>(fraction_digits)];
      if (negative) d = -d;
      return;
    }
    if (is_int) {
      const auto r = std::from_chars(start, p_, i);
      if (r.ec == std::errc()) {
        d = static_cast<double>(i);
        return;
      }
      is_int = false;  // beyond int64: keep it as a double
    }
    const auto r = std::from_chars(start, p_, d);
    if (r.ec == std::errc::result_out_of_range) {
      // Beyond a double's range: an overflow becomes +-inf (rejected later as non-finite
      // where read), an underflow (1e-400) +-0 or a subnormal, as strtod rounds it.
      // from_chars leaves `d` untouched in both cases and cannot tell them apart.
      const std::string text(start, p_);
      d = std::strtod(text.c_str(), nullptr);
    } else if (r.ec != std::errc()) {
      syntax("invalid number");
    }
  }

  // Returns whether `out` holds the file's bytes as they are (no escape was decoded).
  bool read_string(std::string& out) {
    ++p_;  // opening quote
    out.clear();
    const char* run = p_;
    bool raw = true;
    for (;;) {
      p_ = skip_plain(p_, end_);
      if (p_ >= end_) syntax("unexpected end of file (truncated?) inside a string");
      const char c = *p_;
      if (c == '"') {
        out.append(run, p_);
        ++p_;
        return raw;
      }
      raw = false;
      if (static_cast<unsigned char>(c) < 0x20) syntax("control character inside a string");
      out.append(run, p_);  // c is a backslash
      ++p_;
      const char e = next("an escape");
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          std::uint32_t cp = read_hex4();
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (end_ - p_ < 2 || p_[0] != '\\' || p_[1] != 'u') syntax("unpaired surrogate in \\u escape");
            p_ += 2;
            const std::uint32_t lo = read_hex4();
            if (lo < 0xDC00 || lo > 0xDFFF) syntax("invalid low surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            syntax("unpaired surrogate in \\u escape");
          }
          append_utf8(out, cp);
          break;
        }
        default: syntax("invalid escape");
      }
      run = p_;
    }
  }

  std::uint32_t read_hex4() {
    if (end_ - p_ < 4) syntax("unexpected end of file (truncated?) in a \\u escape");
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = *p_++;
      v <<= 4;
      if (c >= '0' && c <= '9') v |= static_cast<std::uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f') v |= static_cast<std::uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') v |= static_cast<std::uint32_t>(c - 'A' + 10);
      else syntax("invalid \\u escape");
    }
    return v;
  }

  // Validates and skips any value (nested values inside records).
  void skip_value(int depth) {
    if (depth > kMaxDepth) syntax("nesting deeper than " + std::to_string(kMaxDepth));
    ws();
    const char c = peek();
    if (c == '"') {
      read_string(scratch_);
    } else if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++p_;
      ws();
      if (peek() == close) {
        ++p_;
        return;
      }
      for (;;) {
        ws();
        if (c == '{') {
          if (peek() != '"') syntax("expected a member name");
          read_string(scratch_);
          ws();
          if (next("':'") != ':') syntax("expected ':' after a member name");
        }
        skip_value(depth + 1);
        ws();
        const char e = next("',' or a closing bracket");
        if (e == close) return;
        if (e != ',') syntax("expected ',' or a closing bracket");
      }
    } else if (c == 't' || c == 'f' || c == 'n') {
      read_literal();
    } else {
      double d;
      std::int64_t i;
      bool is_int;
      read_number(d, i, is_int);
    }
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  const std::function<void(const FlatRecord&)>& on_record_;
  Scanned scanned_;
  const std::atomic<bool>* abandon_;
  std::size_t released_ = 0;  // bytes before it handed to scanned_ (from the piece's start)
  std::size_t next_scanned_ = kScannedStepBytes;
  FlatRecord record_;
  std::string scratch_;
};

void parse_json_records(std::string_view bytes, const std::filesystem::path& path,
                        const std::string& table,
                        const std::function<void(const FlatRecord&)>& on_record) {
  RecordScanner(bytes, path, table, on_record).run();
}

namespace {

// Reads the whole of `file` on this thread; a scan error is reported as the file's
// having changed if it did (check_unchanged).
void read_mapped(MappedFile& file, const std::filesystem::path& path, const std::string& table,
                 const std::function<void(const FlatRecord&)>& on_record) {
  try {
    RecordScanner(file.bytes(), path, table, on_record,
                  [&file](std::size_t from, std::size_t to) { file.release(from, to); })
        .run();
  } catch (...) {
    file.check_unchanged();
    throw;
  }
  file.check_unchanged();
}

// The '{' of the first record that starts at or after the middle of `bytes`: a '}', then
// ',', then '{' with only whitespace between. Only a guess (a string may hold "},{"),
// which run_head checks; npos if there is none.
std::size_t split_point(std::string_view bytes) {
  const std::size_t n = bytes.size();
  for (std::size_t i = bytes.find('}', n / 2); i != std::string_view::npos; i = bytes.find('}', i + 1)) {
    std::size_t j = i + 1;
    while (j < n && is_ws(bytes[j])) ++j;
    if (j == n || bytes[j] != ',') continue;
    ++j;
    while (j < n && is_ws(bytes[j])) ++j;
    if (j < n && bytes[j] == '{') return j;
  }
  return std::string_view::npos;
}

}  // namespace

void read_json_records(const std::filesystem::path& path, const std::string& table,
                       const std::function<void(const FlatRecord&)>& on_record) {
  MappedFile file(path);
  read_mapped(file, path, table, on_record);
}

void read_json_records_in_halves(const std::filesystem::path& path, const std::string& table,
                                 std::size_t min_split_bytes,
                                 const std::function<void(int, const FlatRecord&)>& on_record,
                                 const std::function<void()>& restart) {
  MappedFile file(path);
  const auto sequential = [&] {
    read_mapped(file, path, table, [&](const FlatRecord& r) { on_record(0, r); });
  };
  const std::string_view bytes = file.bytes();
  const std::size_t split = bytes.size() >= min_split_bytes && std::thread::hardware_concurrency() >= 2
                                ? split_point(bytes)
                                : std::string_view::npos;
  if (split == std::string_view::npos) return sequential();

  const auto release = [&file](std::size_t from, std::size_t to) { file.release(from, to); };
  // Either half failing stops the other at its next record: its work is thrown away.
  std::atomic<bool> abandon{false};
  bool tail_ok = false;
  const std::function<void(const FlatRecord&)> tail_sink = [&](const FlatRecord& r) { on_record(1, r); };
  std::thread tail([&] {
    try {
      tail_ok = RecordScanner(bytes, path, table, tail_sink, release, &abandon).run_tail(split);
    } catch (...) {
      // Reported, if it is real, by the sequential read below.
    }
    if (!tail_ok) abandon.store(true, std::memory_order_relaxed);
  });
  bool head_ok = false;
  try {
    const std::function<void(const FlatRecord&)> head_sink = [&](const FlatRecord& r) { on_record(0, r); };
    head_ok = RecordScanner(bytes, path, table, head_sink, release, &abandon).run_head(split);
  } catch (...) {
    // Reported, if it is real, by the sequential read below.
  }
  if (!head_ok) abandon.store(true, std::memory_order_relaxed);
  tail.join();
  if (head_ok && tail_ok) return file.check_unchanged();
  // A half's error in its own terms (record numbers from its start) is not the one to
  // report: read again from the top, as if no split had been tried.
  file.check_unchanged();
  restart();
  sequential();
}

}  // namespace covernet::data::nuscenes
