// prediction_scenes.json (first byte even) or splits.json (odd) of a dataroot, then
// every split it offers.
#include "covernet/data/nuscenes/split.hpp"
#include "fuzz_support.hpp"

using namespace covernet::data::nuscenes;
namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const fs::path dir = covernet::fuzz::scratch() / "split" / "maps" / "prediction";
  fs::create_directories(dir);
  const std::string valid_scenes =
      R"({"scene-0103": [")" + std::string(32, 'a') + "_" + std::string(32, '1') + R"("], "world-1": []})";
  const std::string valid_splits = R"({"train": ["world-1"], "val": ["scene-0103"]})";
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const bool scenes = data[0] % 2 == 0;
  covernet::fuzz::write_file(dir / "prediction_scenes.json", scenes ? bytes : std::string_view(valid_scenes));
  covernet::fuzz::write_file(dir / "splits.json", scenes ? std::string_view(valid_splits) : bytes);
  return covernet::fuzz::refuse_cleanly(dir.string(), [&] {
    for (const std::string& name : available_split_names(dir.parent_path().parent_path())) {
      load_prediction_split(dir.parent_path().parent_path(), name);
    }
  });
}
