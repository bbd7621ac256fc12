#pragma once
// Rasters as 8-bit RGB PNG files (the devkit's references are saved that way).

#include <filesystem>

#include "covernet/raster/rasterizer.hpp"

namespace covernet::raster {

// Writes `image` atomically (io::write_file_atomic). InputError naming the path on failure.
void write_png(const std::filesystem::path& path, const Image& image);
// Reads an RGB (or grey / RGBA: converted to RGB) PNG. InputError naming the path when it
// is missing or not a PNG.
Image read_png(const std::filesystem::path& path);

}  // namespace covernet::raster
