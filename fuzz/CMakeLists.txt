# libFuzzer targets for every parser of covernet: not part of the main build. Built and
# run by scripts/fuzz [SECONDS] with clang (Debian's clang 14):
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
# The libraries the parsers live in (core, io, geometry, trajset, data, predict) are
# compiled from src/ again with -fsanitize=fuzzer-no-link,address,undefined; each target
# links -fsanitize=fuzzer. A target throws nothing but covernet::InputError for a refused
# input: anything else (another exception, a crash, ASan/UBSan, a timeout, an allocation
# over -malloc_limit_mb) is a finding.
cmake_minimum_required(VERSION 3.25)
project(covernet_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/: libFuzzer needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
get_filename_component(COVERNET_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
set(COVERNET_INCLUDE_ROOT ${COVERNET_ROOT}/src)

add_compile_options(-ffp-contract=off -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                    -fno-omit-frame-pointer -Wno-unknown-pragmas)
add_link_options(-fsanitize=address,undefined)

find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
# trajset's greedy cover uses OpenMP; the parsers do not. Without libomp the pragmas are
# ignored.
find_package(OpenMP QUIET)
if(NOT TARGET OpenMP::OpenMP_CXX)
  add_library(OpenMP::OpenMP_CXX INTERFACE IMPORTED)
endif()

include(${COVERNET_ROOT}/cmake/covernet.cmake)
foreach(module core io geometry trajset data predict)
  add_subdirectory(${COVERNET_ROOT}/src/covernet/${module} ${CMAKE_CURRENT_BINARY_DIR}/lib/${module})
endforeach()

# fuzz_<name> from <name>.cpp.
function(covernet_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} ${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${name} PRIVATE ${COVERNET_INCLUDE_ROOT})
endfunction()

covernet_fuzz_target(json_records DEPS covernet::data)
covernet_fuzz_target(tables DEPS covernet::data)
covernet_fuzz_target(map_expansion DEPS covernet::data)
covernet_fuzz_target(split DEPS covernet::data)
covernet_fuzz_target(submission DEPS covernet::predict)
covernet_fuzz_target(npy DEPS covernet::io)
covernet_fuzz_target(pickle DEPS covernet::trajset)
covernet_fuzz_target(dynamic_set DEPS covernet::trajset)
target_compile_definitions(fuzz_tables PRIVATE COVERNET_FUZZ_WORLD="${CMAKE_CURRENT_SOURCE_DIR}/tables_world")
