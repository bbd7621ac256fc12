#pragma once
// Shared by the libFuzzer targets: a scratch folder of this process for parsers that read
// files, and the rule that an InputError is a clean refusal (anything else escapes and
// libFuzzer reports it).

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "covernet/core/error.hpp"

namespace covernet::fuzz {

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("covernet_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Runs `f`; an InputError must name `file` (else abort: an unlocated message is a finding).
template <typename F>
int refuse_cleanly(const std::string& file, F&& f) {
  try {
    f();
  } catch (const covernet::InputError& e) {
    if (std::string_view(e.what()).find(file) == std::string_view::npos) __builtin_trap();
  }
  return 0;
}

}  // namespace covernet::fuzz
