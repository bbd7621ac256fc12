cmake_minimum_required(VERSION 3.25)
project(covernet VERSION 0.1.0 LANGUAGES CXX)

# covernet: one library target per module (src/covernet/<module>), one executable
# (build/covernet), one GoogleTest binary per module (tests/<module>). libtorch is
# confined to model/ and train/ so that everything else builds and tests without it.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(COVERNET_BUILD_TESTS "Build the GoogleTest suites" ON)
option(COVERNET_BUILD_BENCH "Build the bench/ programs" ON)
option(COVERNET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# Results must not depend on whether the compiler contracts a*b+c into an FMA: the
# greedy cover is specified to equal a float32 numpy reference bit for bit.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off)
if(COVERNET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)

# cairo draws the pictures (viz/: plots, trajectory sets, the report's figures, the built-in
# world's overviews). AUTO: when pkg-config finds it; ON: required; OFF: left out, as on a
# GPU machine without Debian's packages. Without it viz::pictures_available() is false,
# the experiment writes its report without figures and the picture commands say why;
# everything else (training included) builds and runs the same.
set(COVERNET_WITH_CAIRO AUTO CACHE STRING "Draw pictures with cairo: AUTO, ON or OFF")
set_property(CACHE COVERNET_WITH_CAIRO PROPERTY STRINGS AUTO ON OFF)
set(COVERNET_CAIRO_TARGET "")
if(NOT COVERNET_WITH_CAIRO STREQUAL "OFF")
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(CAIRO QUIET IMPORTED_TARGET GLOBAL cairo)
  endif()
  if(CAIRO_FOUND)
    set(COVERNET_CAIRO_TARGET PkgConfig::CAIRO)
  elseif(COVERNET_WITH_CAIRO STREQUAL "ON")
    message(FATAL_ERROR "COVERNET_WITH_CAIRO=ON, but pkg-config does not find cairo (Debian: libcairo2-dev)")
  endif()
endif()
if(COVERNET_CAIRO_TARGET)
  message(STATUS "covernet: cairo ${CAIRO_VERSION} found: pictures are drawn")
else()
  message(STATUS "covernet: without cairo (COVERNET_WITH_CAIRO=${COVERNET_WITH_CAIRO}): no pictures")
endif()

# The project root is the include root: #include "covernet/<module>/<file>.hpp".
set(COVERNET_INCLUDE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/src)

include(cmake/covernet.cmake)

# Modules, each a library covernet_<module> (src/covernet/<module>/CMakeLists.txt) with
# its tests in tests/<module>/. model/ and train/ (libtorch) are added only when Torch
# is found, so that everything else always builds and tests.
# Torch: Debian's libtorch-dev (CPU). Without it the learned models, training and the
# experiment's learned stages are left out and everything else still builds and tests.
find_package(Torch QUIET)
set(COVERNET_MODULES core io geometry trajset data predict eval raster synth viz config)
if(Torch_FOUND)
  message(STATUS "covernet: libtorch ${Torch_VERSION} found: building model/ and train/")
  list(APPEND COVERNET_MODULES model train)
else()
  message(STATUS "covernet: libtorch not found: model/ and train/ are left out")
endif()
list(APPEND COVERNET_MODULES experiment cli)
foreach(module IN LISTS COVERNET_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/covernet/${module}/CMakeLists.txt)
    add_subdirectory(src/covernet/${module})
  endif()
endforeach()

if(COVERNET_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  foreach(module IN LISTS COVERNET_MODULES)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/${module}/CMakeLists.txt)
      add_subdirectory(tests/${module})
    endif()
  endforeach()
endif()

if(COVERNET_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python package (python/, docs/python.md): `import covernet` for Debian's interpreter.
# Python is pinned to /usr/bin/python3 so that another python3 on PATH (without Debian's
# numpy) is not picked. On by default when pybind11 (pybind11-dev) and that interpreter's
# development files are found, except in sanitizer builds (an instrumented extension does
# not load into an uninstrumented interpreter).
set(COVERNET_PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the Python package is built for")
set(Python3_EXECUTABLE ${COVERNET_PYTHON_EXECUTABLE})
find_package(Python3 COMPONENTS Interpreter Development QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND AND NOT COVERNET_SANITIZE)
  option(COVERNET_BUILD_PYTHON "Build the Python package (python/)" ON)
else()
  option(COVERNET_BUILD_PYTHON "Build the Python package (python/)" OFF)
  if(COVERNET_SANITIZE AND NOT COVERNET_BUILD_PYTHON)
    message(STATUS "covernet: sanitizer build: the Python package is left out")
  elseif(NOT COVERNET_BUILD_PYTHON)
    message(STATUS "covernet: pybind11 or the development files of ${COVERNET_PYTHON_EXECUTABLE} not found: the Python package is left out")
  endif()
endif()
if(COVERNET_BUILD_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "COVERNET_BUILD_PYTHON=ON needs pybind11 (pybind11-dev) and the development files of ${COVERNET_PYTHON_EXECUTABLE} (python3-dev)")
  endif()
  add_subdirectory(python)
endif()

# Installing the C++ library (docs/library.md): `cmake --install <build> --component library`
# puts the module libraries, their public headers, the CMake package (find_package(covernet),
# covernet::<module>) and covernet.pc under the prefix; `--component cli` adds bin/covernet.
# tests/install builds a consumer project against such an install.
covernet_install()
if(COVERNET_BUILD_TESTS)
  add_subdirectory(tests/install)
endif()
