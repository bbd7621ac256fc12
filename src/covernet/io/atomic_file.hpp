#pragma once
// Outputs are written whole or not at all: into a temporary file beside the target,
// then renamed over it. A failure (or an exception thrown by the writer) leaves the
// target untouched and removes the temporary.

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace covernet::io {

// Calls `write` with a binary stream on a temporary file in the target's folder, checks
// the stream, flushes it to disk and renames it to `path`. Throws InputError naming
// `path` when the folder is missing or the write fails.
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write);

// The same for a whole string.
void write_text_atomic(const std::filesystem::path& path, const std::string& text);

// Reads a whole file; throws InputError naming it when it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

}  // namespace covernet::io
