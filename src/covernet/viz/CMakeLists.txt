find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)
covernet_library(viz
  SOURCES canvas.cpp plot.cpp trajset_picture.cpp
  DEPS covernet::core covernet::io covernet::trajset PkgConfig::CAIRO)
