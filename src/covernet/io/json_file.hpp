#pragma once
// JSON files read by every module, with errors located the same way. nlohmann refuses a
// number beyond a double with out_of_range.406 ("number overflow parsing '1e400'"),
// which carries no byte offset, unlike its parse_error: both become InputErrors here.
// Documents nested deeper than kMaxJsonDepth are refused before nlohmann sees them: its
// parser is iterative, but copying or dumping a value recurses once per level, and
// 100 000 levels overflow the stack (found by the config fuzz tests).

#include <cstddef>
#include <exception>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace covernet::io {

// Deepest nesting of arrays and objects a config or meta document may have (ours need 4).
inline constexpr std::size_t kMaxJsonDepth = 64;

// "number 1e400 near byte 17 is beyond the range of a double", finding the literal that
// `e` quotes in `text`; a plainer message when `e` quotes none.
std::string json_number_overflow_message(const std::string& text, const std::exception& e);

// The byte offset of the first bracket that opens level kMaxJsonDepth + 1 (brackets inside
// strings do not count), or npos when the text nests no deeper than that.
std::size_t json_too_deep_at(const std::string& text);

// `text` parsed. InputError "<where>: not valid JSON: ..." for a syntax error, "<where>:
// number ... is beyond the range of a double" for a number no double holds, "<where>:
// nested deeper than 64 levels at byte N" for runaway nesting.
nlohmann::json parse_json_text(const std::string& text, const std::string& where);

// The JSON document in `path` (parse_json_text with the path as `where`).
nlohmann::json read_json_file(const std::filesystem::path& path);

// `text` cut to max_chars for an error message, "..." marking a cut (a key may be 1 MB).
std::string cut_for_message(const std::string& text, std::size_t max_chars = 80);

// `value` as JSON text for an error message, cut to about max_chars ("..." marks a cut):
// a mistyped field may hold a 10 000-element array or a 1 MB string.
std::string json_excerpt(const nlohmann::json& value, std::size_t max_chars = 80);

}  // namespace covernet::io
