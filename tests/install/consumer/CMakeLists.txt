# A project outside covernet's tree that uses an installed covernet (docs/library.md):
#   cmake -S tests/install/consumer -B /tmp/consumer -DCMAKE_PREFIX_PATH=<covernet prefix>
cmake_minimum_required(VERSION 3.25)
project(covernet_consumer LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(covernet 0.1 REQUIRED COMPONENTS trajset geometry raster viz)
message(STATUS "covernet ${covernet_VERSION} from ${covernet_DIR}")

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE covernet::trajset covernet::geometry covernet::raster covernet::viz)

# tests/install sets COVERNET_CHECK_ALL_HEADERS: one translation unit that includes every
# installed header, with every installed module's usage requirements, so that a header
# which includes one that is not installed (a detail/ header, a module left out) fails to
# compile here.
option(COVERNET_CHECK_ALL_HEADERS "Compile every installed covernet header" OFF)
if(COVERNET_CHECK_ALL_HEADERS)
  get_target_property(include_dirs covernet::core INTERFACE_INCLUDE_DIRECTORIES)
  list(GET include_dirs 0 include_dir)
  file(GLOB_RECURSE headers RELATIVE ${include_dir} ${include_dir}/covernet/*.hpp)
  list(SORT headers)
  set(text "// Generated: every installed covernet header.\n")
  foreach(header IN LISTS headers)
    string(APPEND text "#include \"${header}\"\n")
  endforeach()
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp CONTENT "${text}")
  list(LENGTH headers n_headers)
  message(STATUS "all_headers: ${n_headers} installed headers")
  # covernet_MODULES: every module the install holds (set by covernetConfig.cmake).
  list(TRANSFORM covernet_MODULES PREPEND covernet:: OUTPUT_VARIABLE all_modules)
  add_library(all_headers OBJECT ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp)
  target_link_libraries(all_headers PRIVATE ${all_modules})
endif()
