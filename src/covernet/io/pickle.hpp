#pragma once
// A small, strict reader for Python pickles of nested lists/tuples of numbers — the
// format of the published CoverNet trajectory sets (epsilon_{2,4,8}.pkl, protocol 3).
// It executes no Python and builds no objects: any opcode outside the handful such
// files use (GLOBAL, REDUCE, dicts, strings, ...) is an InputError that names the
// opcode and its byte offset.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace covernet::io {

struct PickleValue;
using PickleList = std::vector<std::shared_ptr<PickleValue>>;

// A number or a sequence (list or tuple; both read as lists). Children are shared
// because a pickle's memo lets one object appear in several places (without copies, so
// no input can blow up memory by re-referencing). A list is frozen once it becomes
// another's child, and appending to a frozen list is an error: so no cycle can form, and
// nesting depth (capped at kMaxPickleDepth) is known when a child is attached.
inline constexpr int kMaxPickleDepth = 32;

struct PickleValue {
  std::variant<double, std::int64_t, PickleList> value;
  int height = 0;       // 0 for a number or an empty list; 1 + the tallest child otherwise
  bool frozen = false;  // attached somewhere: no more appends

  bool is_list() const { return std::holds_alternative<PickleList>(value); }
  bool is_number() const { return !is_list(); }
  const PickleList& list() const { return std::get<PickleList>(value); }
  double number() const;  // an int or a float, as a double
};

// Parses pickle bytes; `where` names the source in error messages.
std::shared_ptr<PickleValue> parse_pickle(std::string_view bytes, const std::string& where);
std::shared_ptr<PickleValue> read_pickle(const std::filesystem::path& path);

}  // namespace covernet::io
