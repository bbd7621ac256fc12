find_package(ZLIB REQUIRED)  # png_test.cpp inflates the run encoder's stream
covernet_test(raster
  SOURCES raster_options_test.cpp rasterizer_test.cpp colors_test.cpp exact_warp_test.cpp parity_test.cpp
          png_test.cpp batch_test.cpp label_paint_test.cpp lane_stroke_test.cpp
  DEPS covernet::raster covernet::data nlohmann_json::nlohmann_json ZLIB::ZLIB)

# `covernet raster` end to end: a binary of its own, so that the library tests above
# build without the whole CLI.
covernet_test(raster_cli SOURCES cli_test.cpp DEPS covernet::raster covernet::data nlohmann_json::nlohmann_json)
target_compile_definitions(raster_cli_test PRIVATE COVERNET_CLI="$<TARGET_FILE:covernet>")
add_dependencies(raster_cli_test covernet)
