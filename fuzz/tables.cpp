// A whole dataroot: the first byte picks the table the input replaces in a small valid
// world (fuzz/tables_world/), the rest is that table's file. What loads is used:
// the helper walks every annotation's past and future.
#include <cmath>

#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "fuzz_support.hpp"

using namespace covernet::data::nuscenes;
namespace fs = std::filesystem;

#ifndef COVERNET_FUZZ_WORLD
#define COVERNET_FUZZ_WORLD ""
#endif

namespace {
const char* const kTables[] = {"category", "log", "map", "scene", "sample", "instance", "sample_annotation", "ego_pose"};

const fs::path& world() {
  static const fs::path root = [] {
    const fs::path r = covernet::fuzz::scratch() / "world";
    fs::create_directories(r / "v1.0-fuzz");
    return r;
  }();
  return root;
}

// The pristine table files, read once from the corpus folder next to this source.
std::string pristine(const char* table) {
  const fs::path p = fs::path(COVERNET_FUZZ_WORLD) / (std::string(table) + ".json");
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const bool ready = [] {
    for (const char* t : kTables) covernet::fuzz::write_file(world() / "v1.0-fuzz" / (std::string(t) + ".json"), pristine(t));
    return true;
  }();
  (void)ready;
  const char* table = kTables[data[0] % std::size(kTables)];
  const fs::path path = world() / "v1.0-fuzz" / (std::string(table) + ".json");
  covernet::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  LoadOptions options;
  options.load_ego_pose = true;
  covernet::fuzz::refuse_cleanly(world().string(), [&] {
    const Tables t = Tables::load(world(), "v1.0-fuzz", options);
    const PredictHelper helper(t);
    for (std::size_t a = 0; a < t.sample_annotation.size(); ++a) {
      const auto k = covernet::data::model_input_kinematics(helper.agent_sample(static_cast<RecordIndex>(a)));
      if (!std::isfinite(k.speed_mps) || !std::isfinite(k.acceleration_mps2) || !std::isfinite(k.heading_change_rate_radps)) {
        __builtin_trap();  // NaN reached a model input
      }
    }
  });
  covernet::fuzz::write_file(path, pristine(table));
  return 0;
}
