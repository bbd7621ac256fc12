# The built-in world. Its overview pictures go through viz (cairo where the build has it);
# its drivable-area masks are drawn here and written by raster's PNG encoder, so the world
# itself needs no picture library.
covernet_library(synth
  SOURCES token.cpp path.cpp road_map.cpp map_expansion.cpp traffic.cpp dataroot.cpp overview_png.cpp
          drivable_mask.cpp
  DEPS covernet::core covernet::io covernet::geometry covernet::raster covernet::viz nlohmann_json::nlohmann_json)
