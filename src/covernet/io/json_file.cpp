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

std::size_t json_too_deep_at(const std::string& text) {
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return i;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;  // unbalanced closers are the parser's to report
    }
  }
  return std::string::npos;
}

nlohmann::json parse_json_text(const std::string& text, const std::string& where) {
  if (const std::size_t at = json_too_deep_at(text); at != std::string::npos) {
    throw InputError(located(where, "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels at byte " +
                                        std::to_string(at)));
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(located(where, std::string("not valid JSON: ") + e.what()));
  } catch (const nlohmann::json::out_of_range& e) {
    throw InputError(located(where, json_number_overflow_message(text, e)));
  }
}

nlohmann::json read_json_file(const std::filesystem::path& path) {
  return parse_json_text(read_file(path), path.string());
}

std::string cut_for_message(const std::string& text, std::size_t max_chars) {
  return text.size() > max_chars ? text.substr(0, max_chars) + "..." : text;
}

std::string json_excerpt(const nlohmann::json& value, std::size_t max_chars) {
  // Containers are cut element by element so that a huge one is never dumped whole.
  std::string out;
  if (value.is_array() || value.is_object()) {
    out = value.is_array() ? "[" : "{";
    bool first = true;
    for (auto it = value.begin(); it != value.end(); ++it) {
      if (out.size() > max_chars) break;
      if (!first) out += ",";
      first = false;
      if (value.is_object()) {
        out += nlohmann::json(it.key()).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + ":";
      }
      out += json_excerpt(*it, max_chars);
    }
    out += value.is_array() ? "]" : "}";
  } else {
    out = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  return cut_for_message(out, max_chars);
}

}  // namespace covernet::io
