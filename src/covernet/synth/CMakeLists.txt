find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

covernet_library(synth
  SOURCES token.cpp path.cpp road_map.cpp map_expansion.cpp traffic.cpp dataroot.cpp overview_png.cpp
  DEPS covernet::core covernet::io covernet::geometry nlohmann_json::nlohmann_json PkgConfig::CAIRO)
