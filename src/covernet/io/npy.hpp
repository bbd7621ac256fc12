#pragma once
// NumPy .npy files (format versions 1.0, 2.0 and 3.0), so that numpy users can read and
// write what covernet reads and writes. Supported: little-endian float32 ('<f4') and
// float64 ('<f8') in C order. Anything else (other dtypes, big-endian, Fortran order,
// object arrays, truncated data) is an InputError naming the file and the problem.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace covernet::io {

enum class NpyDtype { kFloat32, kFloat64 };

// An array read from a .npy file, converted to the element type asked for.
template <typename T>
struct NpyArray {
  std::vector<std::size_t> shape;  // C order, outermost first
  std::vector<T> values;           // prod(shape) elements
  NpyDtype stored_dtype = NpyDtype::kFloat32;  // the dtype the file held
};

// Reads a float32 or float64 array and converts it to float32 (float64 values beyond
// the float32 range are an error, not infinities).
NpyArray<float> read_npy_f32(const std::filesystem::path& path);
// Reads a float32 or float64 array as float64 (exact for both).
NpyArray<double> read_npy_f64(const std::filesystem::path& path);

// The same from bytes in memory; `where` names the source in error messages.
NpyArray<float> parse_npy_f32(std::string_view bytes, const std::string& where);

// Writes an array atomically (temporary file, then rename).
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<float>& values);
void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<double>& values);

// The bytes in front of the data of a version 1.0 file holding `shape` of `descr` in C
// order: magic, version, header length and the header dict, padded with spaces and a
// newline so that the data starts on a 64-byte boundary, as numpy writes it (without the
// extra room numpy >= 1.24 leaves for the first axis to grow). Shared by write_npy and
// MappedNpyWriter (mapped_npy.hpp).
std::string npy_preamble(std::string_view descr, const std::vector<std::size_t>& shape);

// "(3, 12, 2)" — shapes in numpy's own spelling, for messages.
std::string shape_string(const std::vector<std::size_t>& shape);

}  // namespace covernet::io
