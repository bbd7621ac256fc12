#include "covernet/io/npy.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::io {

static_assert(std::endian::native == std::endian::little,
              "covernet's .npy reader assumes a little-endian host");

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
};

// A parser for the one Python literal a .npy header holds:
// {'descr': '<f4', 'fortran_order': False, 'shape': (3, 12, 2), }
class HeaderParser {
 public:
  // `offset`: where the header text starts in the file (for messages).
  HeaderParser(std::string_view text, const std::string& file, std::size_t offset)
      : text_(text), file_(file), offset_(offset) {}

  Header parse() {
    Header header;
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = parse_string();
      expect(':');
      if (key == "descr") {
        header.descr = parse_string();
        have_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        header.shape = parse_shape();
        have_shape = true;
      } else {
        fail("unexpected key '" + key + "' in the header");
      }
      skip_space();
      if (peek() == ',') ++pos_;
    }
    if (!have_descr || !have_order || !have_shape) {
      fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    }
    return header;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(located(file_, "not a valid .npy header (" + what + " at byte " +
                                        std::to_string(offset_ + pos_) + ")"));
  }
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
  }
  char peek() {
    skip_space();
    if (pos_ >= text_.size()) fail("unexpected end");
    return text_[pos_];
  }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string parse_string() {
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a string");
    const std::size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string value(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return value;
  }
  bool parse_bool() {
    skip_space();
    if (text_.substr(pos_, 4) == "True") { pos_ += 4; return true; }
    if (text_.substr(pos_, 5) == "False") { pos_ += 5; return false; }
    fail("expected True or False");
  }
  std::vector<std::size_t> parse_shape() {
    std::vector<std::size_t> shape;
    expect('(');
    while (peek() != ')') {
      std::size_t value = 0;
      std::size_t digits = 0;
      while (pos_ < text_.size() && text_[pos_] >= '0' && text_[pos_] <= '9') {
        value = value * 10 + static_cast<std::size_t>(text_[pos_] - '0');
        ++pos_;
        if (++digits > 15) fail("dimension too large");
      }
      if (digits == 0) fail("expected a dimension");
      shape.push_back(value);
      if (peek() == ',') ++pos_;
    }
    ++pos_;
    return shape;
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  const std::string& file_;
  std::size_t offset_;
};

std::size_t element_count(const std::vector<std::size_t>& shape) {
  std::size_t n = 1;
  for (std::size_t d : shape) n *= d;
  return n;
}

// The byte size of a shape, or nullopt when it overflows: a header may claim anything.
std::optional<std::size_t> byte_count(const std::vector<std::size_t>& shape, std::size_t item) {
  std::size_t n = item;
  for (std::size_t d : shape) {
    if (__builtin_mul_overflow(n, d, &n)) return std::nullopt;
  }
  return n;
}

struct RawArray {
  Header header;
  NpyDtype dtype;
  std::string_view bytes;  // the whole file
  std::size_t offset;      // start of the data
};

RawArray parse_raw(std::string_view b, const std::string& file) {
  RawArray raw;
  raw.bytes = b;
  if (b.size() < kMagicSize + 4 || std::memcmp(b.data(), kMagic, kMagicSize) != 0) {
    throw InputError(located(file, "not a .npy file (bad magic)"));
  }
  const auto major = static_cast<unsigned char>(b[6]);
  std::size_t header_len = 0;
  std::size_t header_start = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(b[8]) | (static_cast<unsigned char>(b[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) throw InputError(located(file, "truncated .npy header"));
    for (int i = 3; i >= 0; --i) header_len = (header_len << 8) | static_cast<unsigned char>(b[8 + i]);
    header_start = 12;
  } else {
    throw InputError(located(file, "unsupported .npy format version " + std::to_string(major)));
  }
  if (header_start + header_len > b.size()) {
    throw InputError(located(file, "truncated .npy header"));
  }
  raw.header = HeaderParser(b.substr(header_start, header_len), file, header_start).parse();
  raw.offset = header_start + header_len;
  const std::string& descr = raw.header.descr;
  if (descr == "<f4") {
    raw.dtype = NpyDtype::kFloat32;
  } else if (descr == "<f8") {
    raw.dtype = NpyDtype::kFloat64;
  } else {
    throw InputError(located(file, "dtype '" + descr +
                                       "' is not supported (expected little-endian float32 "
                                       "'<f4' or float64 '<f8')"));
  }
  if (raw.header.fortran_order) {
    throw InputError(located(file, "Fortran-ordered arrays are not supported (save with C order)"));
  }
  const std::size_t item = raw.dtype == NpyDtype::kFloat32 ? 4 : 8;
  const std::optional<std::size_t> bytes = byte_count(raw.header.shape, item);
  if (!bytes) {
    throw InputError(located(file, "shape " + shape_string(raw.header.shape) + " is too large"));
  }
  const std::size_t expected = *bytes;
  if (b.size() - raw.offset != expected) {
    throw InputError(located(
        file, "data holds " + std::to_string(b.size() - raw.offset) + " bytes, shape " +
                  shape_string(raw.header.shape) + " of " + descr + " needs " +
                  std::to_string(expected)));
  }
  return raw;
}

template <typename Stored, typename T>
std::vector<T> convert(const RawArray& raw, const std::string& file) {
  const std::size_t n = element_count(raw.header.shape);
  std::vector<Stored> stored(n);
  // memcpy of zero bytes from or to a null pointer is still undefined (UBSan says so).
  if (n > 0) std::memcpy(stored.data(), raw.bytes.data() + raw.offset, n * sizeof(Stored));
  if constexpr (std::is_same_v<Stored, T>) {
    return stored;
  } else {
    std::vector<T> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      if constexpr (sizeof(T) < sizeof(Stored)) {
        if (std::isfinite(stored[i]) &&
            std::abs(stored[i]) > static_cast<Stored>(std::numeric_limits<T>::max())) {
          throw InputError(located(file, "element " + std::to_string(i) + " = " +
                                             std::to_string(stored[i]) +
                                             " does not fit in float32"));
        }
      }
      out[i] = static_cast<T>(stored[i]);
    }
    return out;
  }
}

template <typename T>
NpyArray<T> parse_as(std::string_view bytes, const std::string& where) {
  const RawArray raw = parse_raw(bytes, where);
  NpyArray<T> out;
  out.shape = raw.header.shape;
  out.stored_dtype = raw.dtype;
  out.values = raw.dtype == NpyDtype::kFloat32 ? convert<float, T>(raw, where)
                                               : convert<double, T>(raw, where);
  return out;
}

template <typename T>
NpyArray<T> read_as(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_as<T>(bytes, path.string());
}

template <typename T>
void write_as(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
              const std::vector<T>& values, const char* descr) {
  if (element_count(shape) != values.size()) {
    throw std::invalid_argument("write_npy: shape " + shape_string(shape) + " does not hold " +
                                std::to_string(values.size()) + " values");
  }
  const std::string preamble = npy_preamble(descr, shape);
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(preamble.data(), static_cast<std::streamsize>(preamble.size()));
    out.write(reinterpret_cast<const char*>(values.data()),
              static_cast<std::streamsize>(values.size() * sizeof(T)));
  });
}

}  // namespace

std::string npy_preamble(std::string_view descr, const std::vector<std::size_t>& shape) {
  std::string header = "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': " +
                       shape_string(shape) + ", }";
  // numpy pads the header with spaces so that the data starts on a 64-byte boundary.
  const std::size_t fixed = kMagicSize + 2 + 2;
  header.append((64 - (fixed + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  if (header.size() > 0xffff) {
    throw std::invalid_argument("npy_preamble: a header of " + std::to_string(header.size()) +
                                " bytes does not fit format 1.0");
  }
  std::string out(kMagic, kMagicSize);
  out += '\x01';  // version 1.0
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>((header.size() >> 8) & 0xff);
  return out + header;
}

std::string shape_string(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

NpyArray<float> read_npy_f32(const std::filesystem::path& path) { return read_as<float>(path); }
NpyArray<float> parse_npy_f32(std::string_view bytes, const std::string& where) {
  return parse_as<float>(bytes, where);
}
NpyArray<double> read_npy_f64(const std::filesystem::path& path) { return read_as<double>(path); }

void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<float>& values) {
  write_as(path, shape, values, "<f4");
}
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<double>& values) {
  write_as(path, shape, values, "<f8");
}

}  // namespace covernet::io
