#pragma once
// What the translation units of covernet._covernet share: the module's parts
// (bindings_nuscenes.cpp, bindings_raster.cpp, bindings_predict.cpp, bindings_eval.cpp, called from
// bindings.cpp's PYBIND11_MODULE),
// the missing-file error and the numpy helpers every part uses the same way.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/tables.hpp"

namespace covernet_python {

namespace py = pybind11;

void bind_nuscenes(py::module_& m);
void bind_raster(py::module_& m);
void bind_predict(py::module_& m);
void bind_eval(py::module_& m);

// A loaded dataroot (covernet.nuscenes.Dataroot): its tables and the PredictHelper over
// them. Shared (std::shared_ptr) by every Rasterizer made from it, so that the tables a
// rasterizer reads outlive it whatever order Python drops the objects in.
struct Dataset {
  explicit Dataset(covernet::data::nuscenes::Tables&& loaded)
      : tables(std::make_shared<const covernet::data::nuscenes::Tables>(std::move(loaded))), helper(*tables) {}
  std::shared_ptr<const covernet::data::nuscenes::Tables> tables;
  covernet::data::nuscenes::PredictHelper helper;  // over *tables
};

// A library error about a path that does not exist: raised as FileNotFoundError (the
// translator is in bindings.cpp).
struct MissingFile : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs `read` on `path`; an InputError while `path` does not exist is a missing file.
template <class F>
auto reading(const std::string& path, F&& read) {
  try {
    return read();
  } catch (const covernet::InputError& e) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw MissingFile(e.what());
    throw;
  }
}

// Runs `read`, which opens files it finds itself (a dataroot's tables, its maps): an
// InputError "<path>: <what>" that says the path is missing ("no such file", "no such
// folder", "missing: table ...", "cannot open") about a path that does not exist is a
// missing file.
// Other messages (a malformed record, an unknown split) stay ValueError.
template <class F>
auto reading_files(F&& read) {
  try {
    return read();
  } catch (const covernet::InputError& e) {
    const std::string_view what = e.what();
    const std::size_t colon = what.find(": ");
    const std::string_view rest = colon == std::string_view::npos ? std::string_view() : what.substr(colon + 2);
    const bool says_missing = rest.starts_with("no such file") || rest.starts_with("no such folder") ||
                              rest.starts_with("missing") || rest.starts_with("cannot open");
    if (colon != std::string_view::npos && colon > 0 && says_missing) {
      std::error_code ec;
      if (!std::filesystem::exists(std::string(what.substr(0, colon)), ec)) throw MissingFile(e.what());
    }
    throw;
  }
}

// A numpy array that owns `values` (no copy), of `shape`.
template <class T>
py::array_t<T> owning_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  if (values.empty()) return py::array_t<T>(shape);
  auto* owner = new std::vector<T>(std::move(values));
  py::capsule base(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owner->data(), base);
}

// `array` made read-only: views into a C++ object that other views share.
template <class A>
A read_only(A array) {
  py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

}  // namespace covernet_python
