#include "covernet/core/safe_name.hpp"

#include "covernet/core/error.hpp"

namespace covernet {

std::string unsafe_file_stem_reason(std::string_view name) {
  if (name.empty()) return "it is empty";
  if (name.size() > 200) return "it is longer than 200 bytes";
  if (name == "." || name == "..") return "it names a folder";
  if (name.front() == '.') return "it starts with '.'";
  if (name.front() == '-') return "it starts with '-'";
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '/' || c == '\\') return "it holds a path separator";
    if (c == ':') return "it holds ':'";
    if (u < 0x20 || u >= 0x7F) return "it holds a control or non-ASCII byte";
  }
  return {};
}

std::string safe_file_stem(std::string_view name, std::string_view what, const std::string& where) {
  const std::string reason = unsafe_file_stem_reason(name);
  if (!reason.empty()) {
    // Show the name escaped so that control bytes cannot garble the terminal.
    std::string shown;
    for (char c : name.substr(0, 80)) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u >= 0x7F) {
        static const char* hex = "0123456789abcdef";
        shown += "\\x";
        shown += hex[u >> 4];
        shown += hex[u & 15];
      } else {
        shown += c;
      }
    }
    if (name.size() > 80) shown += "...";
    throw InputError(located(where, std::string(what) + " '" + shown + "' cannot be a file name: " + reason));
  }
  return std::string(name);
}

}  // namespace covernet
