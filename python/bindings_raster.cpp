// covernet._covernet, the raster part (covernet.raster): the CoverNet input raster of
// agent tokens over a loaded dataroot, one at a time or a batch on C++ threads into one
// caller's uint8 array [N, H, W, 3] (or float32 [N, 3, H, W] / 255, the trainer's layout).
//
// A batch renders each token into a per-thread buffer and copies it into its slice of the
// caller's array, as raster/batch.cpp fills its rasters.npy: the rasterizer goes over the
// image several times (label image, colours, boxes), and a cached buffer beat drawing into
// fresh pages there (docs/raster.md). Nothing of it passes through Python.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "bindings.hpp"
#include "covernet/core/error.hpp"
#include "covernet/raster/batch.hpp"
#include "covernet/raster/raster_options.hpp"
#include "covernet/raster/rasterizer.hpp"

namespace covernet_python {

namespace {

using covernet::InputError;
namespace raster = covernet::raster;

// A rasterizer with the dataset it reads (kept alive by it).
struct PyRasterizer {
  PyRasterizer(std::shared_ptr<const Dataset> d, const raster::RasterOptions& o)
      : dataset(std::move(d)), rasterizer(*dataset->tables, o) {}
  std::shared_ptr<const Dataset> dataset;
  raster::Rasterizer rasterizer;
};

raster::RasterOptions options_of(double resolution_m, double ahead_m, double behind_m, double left_m, double right_m,
                                 double history_s, const std::string& fade, bool devkit_parity) {
  const auto mode = raster::parse_fade_mode(fade);
  if (!mode) throw InputError("fade '" + fade + "': expected value or saturation");
  raster::RasterOptions o;
  o.resolution_m_per_px = resolution_m;
  o.ahead_m = ahead_m;
  o.behind_m = behind_m;
  o.left_m = left_m;
  o.right_m = right_m;
  o.history_s = history_s;
  o.fade = *mode;
  o.devkit_parity = devkit_parity;
  if (const std::string why = o.validate(); !why.empty()) throw InputError("raster parameters: " + why);
  return o;
}

// Threads for n tokens: `threads` (0: every hardware thread), at most one per token.
int thread_count(int threads, std::size_t n) {
  if (threads < 0) throw InputError("threads = " + std::to_string(threads) + ": must be >= 0 (0: all cores)");
  const int wanted = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, std::min<int>(wanted, static_cast<int>(std::max<std::size_t>(1, n))));
}

// Renders tokens[i] into a per-thread buffer and hands it to store(i, buffer) for every i
// on `threads` threads; the first error stops the others and is rethrown (which token
// failed is in its message).
template <class Store>
void render_batch_each(const raster::Rasterizer& r, const std::vector<std::string>& tokens, std::size_t image_bytes,
                       int threads, const Store& store) {
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    std::vector<std::uint8_t> buffer(image_bytes);
    for (std::size_t i = next++; i < tokens.size() && !failed; i = next++) {
      try {
        r.render_into(tokens[i], buffer);
        store(i, buffer);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();  // the calling thread is one of them
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

// Renders tokens[i] into out + i * image_bytes.
void render_batch_into(const raster::Rasterizer& r, const std::vector<std::string>& tokens, std::uint8_t* out,
                       std::size_t image_bytes, int threads) {
  render_batch_each(r, tokens, image_bytes, threads, [&](std::size_t i, const std::vector<std::uint8_t>& rgb) {
    std::memcpy(out + i * image_bytes, rgb.data(), image_bytes);
  });
}

// Renders tokens[i] as float32 CHW in [0, 1] into out + i * 3 * plane: each byte / 255 in
// float, channels first, the arithmetic of the C++ trainer's train::rgb_to_chw
// (train/loader.cpp; that library needs libtorch, so the loop is repeated here).
void render_batch_chw_into(const raster::Rasterizer& r, const std::vector<std::string>& tokens, float* out,
                           std::size_t plane, int threads) {
  render_batch_each(r, tokens, plane * 3, threads, [&](std::size_t i, const std::vector<std::uint8_t>& rgb) {
    float* chw = out + i * 3 * plane;
    for (std::size_t p = 0; p < plane; ++p) {
      for (std::size_t c = 0; c < 3; ++c) chw[c * plane + p] = static_cast<float>(rgb[p * 3 + c]) / 255.0f;
    }
  });
}

}  // namespace

void bind_raster(py::module_& m) {
  py::class_<PyRasterizer>(m, "Rasterizer", "CoverNet input rasters (raster/rasterizer.hpp) over a Dataset.")
      .def(py::init([](std::shared_ptr<Dataset> dataset, double resolution_m, double ahead_m, double behind_m,
                       double left_m, double right_m, double history_s, const std::string& fade, bool devkit_parity) {
             const raster::RasterOptions o =
                 options_of(resolution_m, ahead_m, behind_m, left_m, right_m, history_s, fade, devkit_parity);
             return std::make_unique<PyRasterizer>(std::move(dataset), o);
           }),
           py::arg("dataset"), py::arg("resolution_m"), py::arg("meters_ahead"), py::arg("meters_behind"),
           py::arg("meters_left"), py::arg("meters_right"), py::arg("history_s"), py::arg("fade"),
           py::arg("devkit_parity"))
      .def_property_readonly("rows", [](const PyRasterizer& r) { return r.rasterizer.params().rows(); })
      .def_property_readonly("cols", [](const PyRasterizer& r) { return r.rasterizer.params().cols(); })
      .def_property_readonly("options",
                             [](const PyRasterizer& r) {
                               const raster::RasterOptions& p = r.rasterizer.params();
                               py::dict d;
                               d["resolution_m"] = p.resolution_m_per_px;
                               d["meters_ahead"] = p.ahead_m;
                               d["meters_behind"] = p.behind_m;
                               d["meters_left"] = p.left_m;
                               d["meters_right"] = p.right_m;
                               d["history_s"] = p.history_s;
                               d["fade"] = std::string(raster::fade_mode_name(p.fade));
                               d["devkit_parity"] = p.devkit_parity;
                               return d;
                             })
      .def(
          "render",
          [](const PyRasterizer& r, const std::string& token) {
            raster::Image image;
            {
              py::gil_scoped_release release;
              image = reading_files([&] { return r.rasterizer.render(token); });
            }
            return owning_array(std::move(image.rgb), {image.rows, image.cols, 3});
          },
          py::arg("token"), "uint8 [rows, cols, 3] raster of agent token <instance>_<sample>.")
      .def(
          "render_batch",
          [](const PyRasterizer& r, const std::vector<std::string>& tokens, py::array out, int threads) {
            const raster::RasterOptions& p = r.rasterizer.params();
            const std::vector<py::ssize_t> want{static_cast<py::ssize_t>(tokens.size()), p.rows(), p.cols(), 3};
            // No conversion: a converted copy would be filled and the caller's array not.
            if (!py::isinstance<py::array_t<std::uint8_t>>(out) || out.ndim() != 4 ||
                !std::equal(want.begin(), want.end(), out.shape()) ||
                !(out.flags() & py::array::c_style) || !out.writeable()) {
              throw InputError("out: expected a writeable C-contiguous uint8 array of shape (" +
                               std::to_string(want[0]) + ", " + std::to_string(want[1]) + ", " +
                               std::to_string(want[2]) + ", 3)");
            }
            const int n_threads = thread_count(threads, tokens.size());
            auto* data = static_cast<std::uint8_t*>(out.mutable_data());
            const std::size_t image_bytes = static_cast<std::size_t>(p.rows()) * p.cols() * 3;
            py::gil_scoped_release release;
            reading_files([&] {
              render_batch_into(r.rasterizer, tokens, data, image_bytes, n_threads);
              return 0;
            });
          },
          py::arg("tokens"), py::arg("out"), py::arg("threads"),
          "Fills out[i] with the raster of tokens[i] on `threads` threads (0: all cores).")
      .def(
          "render_batch_chw",
          [](const PyRasterizer& r, const std::vector<std::string>& tokens, py::array out, int threads) {
            const raster::RasterOptions& p = r.rasterizer.params();
            const std::vector<py::ssize_t> want{static_cast<py::ssize_t>(tokens.size()), 3, p.rows(), p.cols()};
            if (!py::isinstance<py::array_t<float>>(out) || out.ndim() != 4 ||
                !std::equal(want.begin(), want.end(), out.shape()) ||
                !(out.flags() & py::array::c_style) || !out.writeable()) {
              throw InputError("out: expected a writeable C-contiguous float32 array of shape (" +
                               std::to_string(want[0]) + ", 3, " + std::to_string(want[2]) + ", " +
                               std::to_string(want[3]) + ")");
            }
            const int n_threads = thread_count(threads, tokens.size());
            auto* data = static_cast<float*>(out.mutable_data());
            const std::size_t plane = static_cast<std::size_t>(p.rows()) * p.cols();
            py::gil_scoped_release release;
            reading_files([&] {
              render_batch_chw_into(r.rasterizer, tokens, data, plane, n_threads);
              return 0;
            });
          },
          py::arg("tokens"), py::arg("out"), py::arg("threads"),
          "Fills out[i] with the raster of tokens[i] as float32 [3, rows, cols] / 255 on `threads` threads.")
      .def(
          "load_maps",
          [](const PyRasterizer& r, const std::vector<std::string>& tokens) {
            py::gil_scoped_release release;
            return reading_files(
                [&] { return raster::load_maps_of(r.rasterizer, *r.dataset->tables, tokens); });
          },
          py::arg("tokens"), "Loads and indexes the maps of `tokens` now (else on first use); returns how many.");
}

}  // namespace covernet_python
