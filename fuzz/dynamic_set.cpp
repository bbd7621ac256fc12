// A dynamic / hybrid set file; what loads is materialised where that is cheap and must
// be finite.
#include <cmath>

#include "covernet/trajset/set_file.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = covernet::fuzz::scratch() / "fuzz-set.json";
  covernet::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  return covernet::fuzz::refuse_cleanly(path.string(), [&] {
    const auto set = covernet::trajset::read_dynamic_set(path);
    const auto& b = set.model.bicycle;
    if (static_cast<double>(b.horizon) * std::ceil(b.dt_s / b.step_s) * static_cast<double>(set.profiles.size()) <= 2e4) {
      const auto materialised = set.materialise(7.3);  // named: values() refers into it
      for (float v : materialised.values()) {
        if (!std::isfinite(v)) __builtin_trap();
      }
    }
  });
}
