#pragma once
// Many outputs of one command (a folder of rasters): each file still appears whole or
// not at all (temporary beside it, then rename), but the fsync that write_file_atomic
// does per file is left to one sync_filesystem call at the end. An fsync each cost
// ~3.9 ms per 36 KiB PNG on the development machine (ext4), ten times the raster itself.
// Until that call returns, a crash may leave renamed files whose data never reached disk;
// a command reports success only after it.

#include <cstdint>
#include <filesystem>
#include <span>

namespace covernet::io {

// Writes `bytes` to a temporary beside `path` and renames it over `path`, without fsync.
// InputError naming `path` on failure (the temporary is removed).
void write_file_renamed(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

// Flushes everything written to the filesystem that holds `folder` (syncfs(2)).
// InputError naming `folder` when it cannot.
void sync_filesystem(const std::filesystem::path& folder);

}  // namespace covernet::io
