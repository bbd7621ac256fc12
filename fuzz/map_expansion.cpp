// A map expansion file, then the queries a rasterizer and the off-road metric make.
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "fuzz_support.hpp"

using namespace covernet::data::nuscenes;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = covernet::fuzz::scratch() / "fuzz-map.json";
  covernet::fuzz::write_file(path, std::string_view(reinterpret_cast<const char*>(data), size));
  return covernet::fuzz::refuse_cleanly(path.string(), [&] {
    const MapExpansion m = MapExpansion::load(path);
    for (const Box& box : {Box{-5, -5, 30, 30}, Box{-1e300, -1e300, 1e300, 1e300}}) {
      for (int l = 0; l < kMapLayerCount; ++l) m.records_in_box(static_cast<MapLayer>(l), box);
      m.lanes_in_box(box, 0.5);
    }
  });
}
