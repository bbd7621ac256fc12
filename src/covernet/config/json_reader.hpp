#pragma once
// The one strict reader of JSON config objects (training, experiment and model configs).
// It reads an object field by field and enforces the same rules everywhere:
//   - every message is "<where>: <path>: <what>", <path> the field's full path from the
//     top of the file ("models[2].training.optimizer.lr"), so a user finds it at once;
//   - a key nobody read is an error ("unknown field"), not a silently ignored typo;
//   - null is refused like any other value of the wrong type, with one message ("is
//     null: leave the field out for its default"): a config either says what it means
//     or leaves the key out;
//   - integers that the target type cannot hold are refused (nlohmann's get<int> would
//     wrap 4294967297 to 1), as are non-finite numbers;
//   - values quoted in messages are cut (io::json_excerpt), keys too.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/kinds.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::config {

// "a.b" / "a[3]" / "b" (no leading dot at the top).
std::string join_path(const std::string& path, std::string_view key);

class ObjectReader {
 public:
  // `where`: the file (or what stands for it) in messages. `path`: where this object sits
  // in the file ("" for the top level). InputError when `j` is not an object.
  ObjectReader(const nlohmann::json& j, std::string where, std::string path = "");
  // The reader refers to `j`: it must outlive the reader (no temporaries).
  ObjectReader(nlohmann::json&& j, std::string where, std::string path = "") = delete;

  const std::string& where() const { return where_; }
  const std::string& path() const { return path_; }
  std::string path_of(std::string_view key) const { return join_path(path_, key); }
  // "<where>: <path>.<key>: <what>" as an InputError; key "" names this object itself.
  [[noreturn]] void fail(std::string_view key, const std::string& what) const;

  bool has(std::string_view key) const { return j_.contains(key); }
  // The value of `key`, marked as read; nullptr when absent. A null value fails.
  const nlohmann::json* get(std::string_view key);
  // Like get(), failing "is required (<what>)" when absent.
  const nlohmann::json& require(std::string_view key, std::string_view what);

  // Each sets `out` when the key is present (and leaves it alone when absent), failing
  // with the field's path when the value has the wrong type.
  void string(std::string_view key, std::string& out);
  void path(std::string_view key, std::filesystem::path& out);
  void boolean(std::string_view key, bool& out);
  // Finite numbers; with `min`, values below it (or at it, with min_exclusive) fail.
  void number(std::string_view key, double& out, std::optional<double> min = std::nullopt,
              bool min_exclusive = false);
  template <typename Int>
  void integer(std::string_view key, Int& out, std::optional<long long> min = std::nullopt);
  // Distinct finite numbers > 0 (>= 0 with allow_zero).
  void numbers(std::string_view key, std::vector<double>& out, bool allow_zero = false);
  // Distinct integers in [min, max].
  void integers(std::string_view key, std::vector<int>& out, int min, int max, bool distinct = true);
  void strings(std::string_view key, std::vector<std::string>& out);
  // A kind spelt as kinds.hpp names it ("'x' is not one of a, b, c" otherwise).
  template <typename E>
  void enumeration(std::string_view key, E& out);
  // A nested object, as a reader of its own (nullopt when absent).
  std::optional<ObjectReader> object(std::string_view key);

  // Fails on the first key that no call above read.
  void finish() const;

 private:
  [[noreturn]] void type_error(std::string_view key, const char* expected, const nlohmann::json& v) const;
  // Whether integer `v` lies in [lo, hi] without wrapping.
  static bool integer_fits(const nlohmann::json& v, long long lo, unsigned long long hi);

  const nlohmann::json& j_;
  std::string where_, path_;
  std::vector<std::string> seen_;
};

template <typename Int>
void ObjectReader::integer(std::string_view key, Int& out, std::optional<long long> min) {
  const nlohmann::json* v = get(key);
  if (v == nullptr) return;
  if (!v->is_number_integer()) type_error(key, "an integer", *v);
  using Limits = std::numeric_limits<Int>;
  const long long lo = std::is_unsigned_v<Int> ? 0LL : static_cast<long long>(Limits::min());
  const auto hi = static_cast<unsigned long long>(Limits::max());
  // nlohmann stores integers >= 0 as unsigned and negative ones as signed.
  const bool negative = !v->is_number_unsigned() && v->template get<long long>() < 0;
  if (std::is_unsigned_v<Int> && negative) fail(key, io::json_excerpt(*v) + " must be >= 0");
  if (!integer_fits(*v, lo, hi)) {
    fail(key, io::json_excerpt(*v) + " is out of range (at most " + std::to_string(Limits::max()) + ")");
  }
  if (min && !(v->is_number_unsigned() && *min <= 0) &&
      (v->is_number_unsigned() ? v->template get<unsigned long long>() < static_cast<unsigned long long>(*min)
                               : v->template get<long long>() < *min)) {
    fail(key, io::json_excerpt(*v) + " must be >= " + std::to_string(*min));
  }
  out = v->template get<Int>();
}

template <typename E>
void ObjectReader::enumeration(std::string_view key, E& out) {
  std::string text(name(out));
  string(key, text);
  const std::optional<E> parsed = parse<E>(text);
  if (!parsed) fail(key, "'" + io::cut_for_message(text) + "' is not one of " + choices<E>());
  out = *parsed;
}

}  // namespace covernet::config
