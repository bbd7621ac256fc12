#pragma once
// Shared helpers of the subcommands: the closing JSON line and output checks.

#include <filesystem>
#include <nlohmann/json.hpp>

namespace covernet::cli {

// Prints `summary` on one line to stdout (the last line a subcommand prints there).
void print_summary(const nlohmann::json& summary);

// Fails early, before long work, when an output's folder does not exist.
void check_output_path(const std::filesystem::path& path, const std::string& flag);

// Fails early when `flag` asks for a picture and this build draws none (no cairo:
// viz::pictures_available()), naming the flag.
void check_pictures_available(const std::string& flag);

}  // namespace covernet::cli
