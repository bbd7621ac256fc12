// A pickled trajectory set ([K][T][2] nested lists), through the pickle reader and
// set_io's shape checks.
#include "covernet/trajset/set_io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = covernet::fuzz::scratch() / "fuzz.pkl";
  covernet::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  return covernet::fuzz::refuse_cleanly(path.string(), [&] { covernet::trajset::read_trajectory_set(path); });
}
