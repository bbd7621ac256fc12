#pragma once
// JSON files read by every module, with errors located the same way. nlohmann refuses a
// number beyond a double with out_of_range.406 ("number overflow parsing '1e400'"),
// which carries no byte offset, unlike its parse_error: both become InputErrors here.

#include <exception>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace covernet::io {

// "number 1e400 near byte 17 is beyond the range of a double", finding the literal that
// `e` quotes in `text`; a plainer message when `e` quotes none.
std::string json_number_overflow_message(const std::string& text, const std::exception& e);

// The JSON document in `path`. InputError "<path>: not valid JSON: ..." for a syntax error,
// "<path>: number ... is beyond the range of a double" for a number no double holds.
nlohmann::json read_json_file(const std::filesystem::path& path);

}  // namespace covernet::io
