#include "covernet/raster/batch.hpp"

#include <atomic>
#include <chrono>
#include <exception>
#include <mutex>
#include <set>
#include <thread>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/bulk_write.hpp"
#include "covernet/io/mapped_npy.hpp"

namespace covernet::raster {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Per-thread sums, added up after the join.
struct ThreadTimes {
  double render_s = 0.0, write_s = 0.0;
  std::size_t bytes = 0;
};

// Runs `one(i, times)` for every i < n on `threads` threads (each i once, in rising order
// per thread), polling `on_progress`. Stops at the first exception and rethrows it.
std::vector<ThreadTimes> for_each_token(std::size_t n, int threads, const std::function<void(std::size_t)>& on_progress,
                                        const std::function<void(std::size_t, ThreadTimes&)>& one) {
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::vector<ThreadTimes> times(static_cast<std::size_t>(threads));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      for (std::size_t i = next++; i < n && !failed; i = next++) {
        try {
          one(i, times[static_cast<std::size_t>(t)]);
        } catch (...) {
          std::lock_guard lock(error_mutex);
          if (!error) error = std::current_exception();
          failed = true;
        }
        ++done;
      }
    });
  }
  if (on_progress) {
    while (done < n && !failed) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      on_progress(done);
    }
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  if (on_progress) on_progress(done);
  return times;
}

BatchTimes sum(const std::vector<ThreadTimes>& per_thread, int threads) {
  BatchTimes out;
  out.threads = threads;
  for (const ThreadTimes& t : per_thread) {
    out.render_seconds += t.render_s;
    out.write_seconds += t.write_s;
    out.bytes_written += t.bytes;
  }
  return out;
}

BatchTimes write_pngs(const Rasterizer& rasterizer, const std::vector<std::string>& tokens, const fs::path& out_dir,
                      const BatchOptions& o) {
  const std::vector<fs::path> paths = png_paths(out_dir, tokens, "raster batch");
  const RasterOptions& p = rasterizer.params();
  thread_local Image image;  // reused across batches: no allocation per raster
  thread_local std::vector<std::uint8_t> bytes;
  const auto per_thread = for_each_token(tokens.size(), o.threads, o.on_progress, [&](std::size_t i, ThreadTimes& t) {
    image.rows = p.rows();
    image.cols = p.cols();
    image.rgb.resize(static_cast<std::size_t>(image.rows) * image.cols * 3);
    const auto start = Clock::now();
    rasterizer.render_into(tokens[i], image.rgb);
    const auto rendered = Clock::now();
    encode_png(image, o.png_compression, bytes);
    io::write_file_renamed(paths[i], bytes);
    t.render_s += std::chrono::duration<double>(rendered - start).count();
    t.write_s += seconds_since(rendered);
    t.bytes += bytes.size();
  });
  BatchTimes times = sum(per_thread, o.threads);
  if (o.sync) {
    const auto start = Clock::now();
    io::sync_filesystem(out_dir);
    times.sync_seconds = seconds_since(start);
    times.write_seconds += times.sync_seconds;
  }
  return times;
}

std::string tokens_text(const std::vector<std::string>& tokens) {
  std::string text;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    if (tokens[i].find_first_of("\r\n") != std::string::npos) {
      throw InputError("raster batch: token " + std::to_string(i) + " holds a line break; tokens.txt could not list it");
    }
    text += tokens[i];
    text += '\n';
  }
  return text;
}

BatchTimes write_npy(const Rasterizer& rasterizer, const std::vector<std::string>& tokens, const fs::path& out_dir,
                     const BatchOptions& o) {
  const std::string text = tokens_text(tokens);
  const RasterOptions& p = rasterizer.params();
  const auto setup_start = Clock::now();
  io::MappedNpyWriter npy(out_dir / kNpyRastersFile, "|u1", 1,
                          {tokens.size(), static_cast<std::size_t>(p.rows()), static_cast<std::size_t>(p.cols()), 3});
  const double setup_s = seconds_since(setup_start);
  // Drawn into a per-thread buffer (it stays in cache while the rasterizer goes over it
  // several times: label image, colours, boxes), then handed to the file with pwrite
  // (MappedNpyWriter::write_slice). Drawing straight into the fresh mapped pages measured
  // slower (one loaded run: 1.46 ms against 0.59 ms per render), and so did copying into
  // the map: its page zeroing and faults cost ~0.35 ms a raster, and its cache misses
  // slowed the next render by ~0.2 ms (docs/raster.md).
  thread_local std::vector<std::uint8_t> buffer;
  const std::size_t slice_bytes = static_cast<std::size_t>(p.rows()) * static_cast<std::size_t>(p.cols()) * 3;
  const auto per_thread = for_each_token(tokens.size(), o.threads, o.on_progress, [&](std::size_t i, ThreadTimes& t) {
    buffer.resize(slice_bytes);
    const auto start = Clock::now();
    rasterizer.render_into(tokens[i], buffer);
    const auto rendered = Clock::now();
    npy.write_slice(i, buffer);
    t.render_s += std::chrono::duration<double>(rendered - start).count();
    t.write_s += seconds_since(rendered);
  });
  BatchTimes times = sum(per_thread, o.threads);
  const auto commit_start = Clock::now();
  npy.commit(o.sync);
  const fs::path npy_path = out_dir / kNpyRastersFile;
  try {
    io::write_text_atomic(out_dir / kNpyTokensFile, text);
  } catch (...) {
    // Without its token list the array cannot be used: take it away too.
    std::error_code ignored;
    fs::remove(npy_path, ignored);
    throw;
  }
  times.sync_seconds = seconds_since(commit_start);  // fsync, rename, the token list
  times.write_seconds += setup_s + times.sync_seconds;
  times.bytes_written = npy.file_bytes() + text.size();
  return times;
}

}  // namespace

std::optional<RasterFormat> parse_raster_format(std::string_view name) {
  if (name == "png") return RasterFormat::kPng;
  if (name == "npy") return RasterFormat::kNpy;
  return std::nullopt;
}

std::string_view raster_format_name(RasterFormat format) { return format == RasterFormat::kPng ? "png" : "npy"; }

std::string BatchOptions::validate() const {
  if (threads < 1) return "threads = " + std::to_string(threads) + ": must be >= 1";
  if (const std::string why = png_compression_problem(png_compression); !why.empty()) {
    return "png_compression: " + why;
  }
  return "";
}

std::vector<fs::path> png_paths(const fs::path& out_dir, const std::vector<std::string>& tokens,
                                const std::string& where) {
  std::vector<fs::path> paths;
  paths.reserve(tokens.size());
  for (const auto& t : tokens) paths.push_back(out_dir / (safe_file_stem(t, "token", where) + ".png"));
  return paths;
}

BatchTimes write_raster_batch(const Rasterizer& rasterizer, const std::vector<std::string>& tokens,
                              const fs::path& out_dir, const BatchOptions& options) {
  if (const std::string why = options.validate(); !why.empty()) throw std::invalid_argument("BatchOptions: " + why);
  if (!fs::is_directory(out_dir)) throw InputError(located(out_dir.string(), "raster batch: no such folder"));
  const auto start = Clock::now();
  BatchTimes times = options.format == RasterFormat::kPng ? write_pngs(rasterizer, tokens, out_dir, options)
                                                          : write_npy(rasterizer, tokens, out_dir, options);
  times.wall_seconds = seconds_since(start);
  return times;
}

std::size_t load_maps_of(const Rasterizer& rasterizer, const data::nuscenes::Tables& tables,
                         const std::vector<std::string>& tokens) {
  std::set<std::string> seen;
  std::vector<std::uint8_t> scratch(static_cast<std::size_t>(rasterizer.params().rows()) *
                                    rasterizer.params().cols() * 3);
  for (const std::string& token : tokens) {
    const auto underscore = token.find('_');
    if (underscore == std::string::npos) continue;  // the batch reports it, with its context
    const auto sample_token = data::nuscenes::Token::parse(std::string_view(token).substr(underscore + 1));
    const auto sample = sample_token ? tables.find_sample(*sample_token) : std::nullopt;
    if (!sample) continue;
    if (seen.insert(tables.map_name_of_sample(*sample)).second) rasterizer.render_into(token, scratch);
  }
  return seen.size();
}

}  // namespace covernet::raster
