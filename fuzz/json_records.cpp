// The streaming nuScenes table reader, in memory, with every accessor on each record.
#include <functional>

#include "covernet/data/nuscenes/json_records.hpp"
#include "fuzz_support.hpp"

using namespace covernet::data::nuscenes;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  return covernet::fuzz::refuse_cleanly("fuzz.json", [&] {
    parse_json_records(bytes, "fuzz.json", "sample_annotation", [](const FlatRecord& r) {
      for (const char* key : {"token", "prev", "translation", "rotation", "timestamp", "name", "attribute_tokens"}) {
        const auto quietly = [](auto&& f) {
          try {
            f();
          } catch (const covernet::InputError&) {
          }
        };
        quietly([&] { r.token(key); });
        quietly([&] { r.link(key); });
        quietly([&] { r.text(key); });
        quietly([&] { r.number(key); });
        quietly([&] { r.integer(key); });
        quietly([&] { r.numbers(key, 3); });
        quietly([&] { r.strings(key); });
      }
    });
  });
}
