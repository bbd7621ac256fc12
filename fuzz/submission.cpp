// A prediction-challenge submission, in memory; what parses must be normalisable.
#include "covernet/predict/submission.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return covernet::fuzz::refuse_cleanly("fuzz-sub.json", [&] {
    for (const auto& p : covernet::predict::parse_submission(text, "fuzz-sub.json", {0, 0})) {
      covernet::predict::normalized_probabilities(p);
    }
  });
}
