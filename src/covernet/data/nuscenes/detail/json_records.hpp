#pragma once
// Streams a nuScenes table file — a JSON array of flat records — one record at a time:
// no DOM of trainval's ~500 MB sample_annotation.json is ever built, and the file is
// memory-mapped with the pages already scanned handed back (mapped_file.hpp), so only a
// few MB of it are resident at any time. A dedicated scanner (strict RFC 8259 grammar;
// numbers correctly rounded like any conforming parser: Clinger's exact fast path where
// it applies, std::from_chars elsewhere) rather than nlohmann's SAX interface, which
// measured ~10x slower on these files. A record's fields may be scalars or arrays of scalars;
// anything nested deeper is validated and kept as "other" (present but unreadable as a
// value). Every error names the file, the table, the record (index and token when it
// has one) and the field; syntax errors also the byte offset.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/data/nuscenes/token.hpp"

namespace covernet::data::nuscenes {

struct FieldValue {
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kOther };
  Kind kind = Kind::kNull;
  bool boolean = false;
  double number = 0.0;
  std::int64_t integer = 0;  // exact when is_integer
  bool is_integer = false;
  std::string text;
  // For kArray: elements that are numbers, strings, or neither (then array_other).
  std::vector<double> numbers;
  std::vector<std::string> strings;
  std::size_t array_size = 0;
  bool array_other = false;
};

// One record of a table, with checked accessors that throw InputError
// "<file>: <table> record <i> (token <t>): field '<key>' <problem>".
class FlatRecord {
 public:
  const FieldValue* find(std::string_view key) const;
  std::size_t index() const { return index_; }

  Token token(std::string_view key) const;                  // required 32-hex token
  std::optional<Token> link(std::string_view key) const;    // "" or null -> nullopt
  std::string text(std::string_view key) const;            // required string
  std::string text_or(std::string_view key, std::string fallback) const;
  double number(std::string_view key) const;               // required finite number
  std::int64_t integer(std::string_view key) const;        // required integer
  std::vector<double> numbers(std::string_view key, std::size_t size) const;  // finite
  // The same without a copy (no allocation per field): valid until the next record.
  std::span<const double> number_span(std::string_view key, std::size_t size) const;
  std::vector<std::string> strings(std::string_view key) const;

  // "<file>: <table> record <i> (token <t>)" — the location prefix for messages.
  std::string where() const;
  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;

 private:
  friend class RecordScanner;
  const FieldValue& require(std::string_view key) const;

  struct Field {
    std::string name;
    FieldValue value;
    bool name_is_raw = false;  // `name` is the file's bytes (read without escapes)
  };
  std::vector<Field> fields_;  // slots reused record to record
  std::size_t used_ = 0;
  std::size_t index_ = 0;
  std::string file_, table_;
};

// Parses `path` (the file holding `table`) and calls `on_record` for each record in
// order. `on_record` may throw (InputError); the error propagates unchanged. A missing
// file, a truncated or malformed document and a top level other than an array of
// objects are InputErrors naming the file (and the byte offset for syntax errors). So is
// a file that shrinks or is rewritten while it is read ("changed while being read"; see
// mapped_file.hpp), whatever error its vanished bytes would have caused.
void read_json_records(const std::filesystem::path& path, const std::string& table,
                       const std::function<void(const FlatRecord&)>& on_record);

// The same on two threads for a file of at least `min_split_bytes` (on a machine with
// two cores or more): the array is split at a record boundary near its middle and the
// halves scanned at once, half 0's records going to on_record(0, r) on this thread and
// half 1's to on_record(1, r) on another, each half's in file order, r.index() counting
// from the start of its half (so on_record must keep the halves apart, and use r.index()
// only in messages). If either half fails — an error in the scan or from on_record — or
// the split was no record boundary after all (a string holding "},{"), restart() is
// called and the whole file read again on this thread as read_json_records does, every
// record going to on_record(0, r) with its index in the file: the error reported, and
// which of several comes first, is the sequential read's, word for word. A smaller file
// is read that way from the start.
void read_json_records_in_halves(const std::filesystem::path& path, const std::string& table,
                                 std::size_t min_split_bytes,
                                 const std::function<void(int half, const FlatRecord&)>& on_record,
                                 const std::function<void()>& restart);

// The same over bytes already in memory; `path` only names them in messages.
void parse_json_records(std::string_view bytes, const std::filesystem::path& path,
                        const std::string& table,
                        const std::function<void(const FlatRecord&)>& on_record);

}  // namespace covernet::data::nuscenes
