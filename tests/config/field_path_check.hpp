#pragma once
// For the config fuzz tests: a refused config's message must name the actual field at
// fault, by its full path from the top of the file ("models[2].training.optimizer.lr"),
// not merely mention a section. field_path_problem checks that the path a message names
// exists in the input, up to its last component (which may be a required field that is
// absent, or an unknown key that the message quotes cut or escaped).

#include <cctype>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/core/error.hpp"

namespace covernet::testing {

// "a.b[3].c" -> {"a", "b", "[3]", "c"}; empty when the text is not a path.
inline std::vector<std::string> path_components(const std::string& path) {
  std::vector<std::string> out;
  std::string cur;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const char c = path[i];
    if (c == '.') {
      if (cur.empty()) return {};
      out.push_back(cur);
      cur.clear();
    } else if (c == '[') {
      if (!cur.empty()) out.push_back(cur);
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos || close == i + 1) return {};
      for (std::size_t k = i + 1; k < close; ++k) {
        if (!std::isdigit(static_cast<unsigned char>(path[k]))) return {};
      }
      out.push_back(path.substr(i, close - i + 1));
      cur.clear();
      i = close;
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// Empty when `message` (an InputError of parsing `input` from `file`) is located by a
// JSON syntax position or names a field path whose parent exists in `input`; else why not.
inline std::string field_path_problem(const std::string& message, const std::string& file, const std::string& input) {
  const std::string prefix = file + ": ";
  if (message.rfind(prefix, 0) != 0) return "does not start with '" + prefix + "'";
  const std::string rest = message.substr(prefix.size());
  for (const char* syntax : {"not valid JSON", "number ", "nested deeper", "the top level"}) {
    if (rest.rfind(syntax, 0) == 0) return "";
  }
  std::size_t end = rest.find(": ");
  for (const char* stop : {" = ", "/"}) end = std::min(end, rest.find(stop));
  const std::string path = rest.substr(0, end);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(input);
  } catch (const nlohmann::json::exception&) {
    return "the input is not JSON, yet the message names a field";
  }
  // The path's parent must exist in the input: the last component may be a key the
  // message quotes cut or escaped (an unknown field) or one that is absent (a required
  // field), and may itself hold '.' or '['. The top level is every key's possible parent.
  for (std::size_t split = path.size(); split-- > 0;) {
    if (path[split] != '.' && path[split] != '[') continue;
    const std::vector<std::string> parts = path_components(path.substr(0, split));
    if (parts.empty()) continue;
    const nlohmann::json* at = &doc;
    bool found = true;
    for (const std::string& p : parts) {
      if (p.front() == '[') {
        const std::size_t index = std::stoul(p.substr(1, p.size() - 2));
        found = at->is_array() && index < at->size();
        if (found) at = &(*at)[index];
      } else {
        found = at->is_object() && at->contains(p);
        if (found) at = &(*at)[p];
      }
      if (!found) break;
    }
    if (found && (at->is_object() || at->is_array())) return "";
  }
  if (doc.is_object() && !path.empty()) return "";  // a top-level key
  return "no part of '" + path + "' is a field of the input";
}

// For a fuzz callback: `parse()`, whose InputError must name a field of `input` by its
// path (or a syntax position); a std::logic_error (a finding) when it does not.
template <typename Parse>
auto parse_naming_the_field(const std::string& file, const std::string& input, Parse&& parse) {
  try {
    return parse();
  } catch (const InputError& e) {
    if (const std::string p = field_path_problem(e.what(), file, input); !p.empty()) {
      throw std::logic_error(std::string("message '") + e.what() + "': " + p);
    }
    throw;
  }
}

}  // namespace covernet::testing
