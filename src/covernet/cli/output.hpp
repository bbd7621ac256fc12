#pragma once
// Shared helpers of the subcommands: the closing JSON line and output-path checks.

#include <filesystem>
#include <nlohmann/json.hpp>

namespace covernet::cli {

// Prints `summary` on one line to stdout (the last line a subcommand prints there).
void print_summary(const nlohmann::json& summary);

// Fails early, before long work, when an output's folder does not exist.
void check_output_path(const std::filesystem::path& path, const std::string& flag);

}  // namespace covernet::cli
