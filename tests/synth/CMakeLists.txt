covernet_test(synth
  SOURCES token_test.cpp path_test.cpp road_map_test.cpp traffic_test.cpp dataroot_test.cpp overview_png_test.cpp drivable_mask_test.cpp
          loader_test.cpp
  DEPS covernet::synth covernet::data covernet::raster nlohmann_json::nlohmann_json)
