// A .npy file, in memory, as float32 (what trajectory sets and states are read as).
#include "covernet/io/npy.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  return covernet::fuzz::refuse_cleanly("fuzz.npy", [&] { covernet::io::parse_npy_f32(bytes, "fuzz.npy"); });
}
