#pragma once
// Rasters of many agent tokens into a folder, on N threads: `<token>.png` each, or one
// `rasters.npy` ([N, rows, cols, 3] uint8, C order, token order) with `tokens.txt` (one
// token a line) for a training pipeline's np.load(mmap_mode="r"). `covernet raster
// --split` and bench/raster_bench both run this, so the bench times what the CLI does.
//
// Outputs appear whole or not at all: each PNG through a temporary and a rename, the
// .npy under a temporary name until every slice is written. An error in any token stops
// the batch; with npy nothing of the batch remains, with png the PNGs already renamed do.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet::raster {

enum class RasterFormat { kPng, kNpy };

std::optional<RasterFormat> parse_raster_format(std::string_view name);  // "png" | "npy"
std::string_view raster_format_name(RasterFormat format);

struct BatchOptions {
  RasterFormat format = RasterFormat::kPng;
  int png_compression = kDefaultPngCompression;  // 0..9, png.hpp
  int threads = 1;                                // >= 1
  // Flush to disk before returning (png: one syncfs at the end; npy: fsync of the file).
  // Off only for benchmarks that time the CPU side, as the devkit's cv2.imwrite is timed.
  bool sync = true;
  // Called on the calling thread about every 50 ms with the number of rasters done.
  std::function<void(std::size_t)> on_progress;

  std::string validate() const;  // "" when valid, else which field and why
};

// Seconds spent, summed over threads for render and write (on one thread they add up to
// wall_seconds, less thread start and the final sync).
struct BatchTimes {
  double render_seconds = 0.0;  // Rasterizer::render_into
  double write_seconds = 0.0;   // PNG encode + file write, or the .npy slice's write (pwrite); sync included
  double sync_seconds = 0.0;    // the part of write_seconds spent flushing to disk at the end
  double wall_seconds = 0.0;    // the whole batch, start to finish
  int threads = 1;
  std::size_t bytes_written = 0;  // all files written
};

// The files a batch of `format` writes into `out_dir` for `tokens`, in token order
// (PNG names through safe_file_stem: a token that cannot be a file name fails here).
std::vector<std::filesystem::path> png_paths(const std::filesystem::path& out_dir,
                                             const std::vector<std::string>& tokens, const std::string& where);
inline constexpr const char* kNpyRastersFile = "rasters.npy";
inline constexpr const char* kNpyTokensFile = "tokens.txt";

// Renders every token into `out_dir` (which must exist). Rethrows the first error.
BatchTimes write_raster_batch(const Rasterizer& rasterizer, const std::vector<std::string>& tokens,
                              const std::filesystem::path& out_dir, const BatchOptions& options);

// The rasterizer loads each map (tables, polygons, lanes, their index) the first time a
// token on it is rendered. This renders one token per map among `tokens`, so that the
// one-off loading can be timed apart from rendering. Returns the number of maps.
std::size_t load_maps_of(const Rasterizer& rasterizer, const data::nuscenes::Tables& tables,
                         const std::vector<std::string>& tokens);

}  // namespace covernet::raster
