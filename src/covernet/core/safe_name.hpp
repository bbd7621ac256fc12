#pragma once
// Names read from input files (tokens, scene names, map names) become file names
// (`<token>.png`, `maps/expansion/<map>.json`). safe_file_stem() lets through only names
// that cannot leave the folder they are joined to.

#include <string>
#include <string_view>

namespace covernet {

// `name` when it is a safe single path component: 1..200 bytes of printable ASCII, no
// '/', '\\' or ':', not "." or "..", not starting with '.' or '-'. Otherwise throws
// InputError "<where>: <what> '<name>' cannot be a file name: <reason>".
std::string safe_file_stem(std::string_view name, std::string_view what, const std::string& where = {});

// The reason `name` is unsafe, or empty when it is safe.
std::string unsafe_file_stem_reason(std::string_view name);

}  // namespace covernet
