#include "covernet/io/json_file.hpp"

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::io {

std::string json_number_overflow_message(const std::string& text, const std::exception& e) {
  const std::string what = e.what();
  const auto a = what.find('\''), b = what.rfind('\'');
  std::string at;
  if (a != std::string::npos && b > a + 1) {
    const std::string literal = what.substr(a + 1, b - a - 1);
    if (const auto byte = text.find(literal); byte != std::string::npos) at = " near byte " + std::to_string(byte);
    return "number " + literal + at + " is beyond the range of a double";
  }
  return std::string("a number beyond the range of a double: ") + what;
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(located(path.string(), std::string("not valid JSON: ") + e.what()));
  } catch (const nlohmann::json::out_of_range& e) {
    throw InputError(located(path.string(), json_number_overflow_message(text, e)));
  }
}

}  // namespace covernet::io
