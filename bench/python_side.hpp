#pragma once
// The PyTorch-Python half of a bench that times covernet against the same work in
// Python, shared by train_bench, inference_bench and step_bench: runs the command and
// returns the JSON of its last line of stdout (torch may warn on the lines before it),
// or null after saying on stderr why there is none.

#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "covernet/core/tensor_memory.hpp"

namespace covernet::bench {

// Debian's interpreter, where python3-torch installs (a python3 on PATH may lack it).
inline std::string debian_python() {
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

// What to put before the Python command so that the child's malloc keeps freed tensor
// memory as this process's does (core/tensor_memory.hpp), or nothing when it does not:
// the two sides then differ in their framework only.
inline std::string same_malloc_prefix(bool kept_tensor_memory) {
  return kept_tensor_memory ? std::string("GLIBC_TUNABLES=") + core::kKeepFreedTensorMemoryTunables + " "
                            : std::string();
}

// `bench` names the caller in messages; `hint` says what the Python side needs.
inline nlohmann::json run_python_json(const std::string& command, const std::string& bench, const std::string& hint) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) {
    std::cerr << bench << ": could not start the PyTorch-Python side; skipping it\n";
    return nullptr;
  }
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  if (::pclose(pipe) != 0 || out.empty()) {
    std::cerr << bench << ": the PyTorch-Python side did not run (" << hint << "); skipping it\n";
    return nullptr;
  }
  while (!out.empty() && out.back() == '\n') out.pop_back();
  const auto last = out.rfind('\n');
  try {
    return nlohmann::json::parse(out.substr(last == std::string::npos ? 0 : last + 1));
  } catch (const nlohmann::json::exception&) {
    std::cerr << bench << ": the PyTorch-Python side printed no JSON line: " << out << "\n";
    return nullptr;
  }
}

}  // namespace covernet::bench
