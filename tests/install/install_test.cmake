# tests/install's steps, run by CTest as `cmake -DSTEP=<step> ... -P install_test.cmake`:
#   install    cmake --install BUILD_DIR --prefix PREFIX --component library, then check
#              what the prefix holds (the package, covernet.pc, archives, headers; no
#              detail/ folder that no installed header needs; no path into the source or
#              build tree in the package files)
#   cmake      configure tests/install/consumer with CMAKE_PREFIX_PATH=PREFIX (and every
#              installed header in one translation unit), build it, run it
#   pkgconfig  compile and link consumer/main.cpp with
#              `pkg-config --cflags --libs --static covernet`, run it

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    list(JOIN ARGN " " command)
    message(FATAL_ERROR "install test: `${command}` failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
  message(STATUS "${out}")
endfunction()

function(expect_exists path)
  if(NOT EXISTS ${PREFIX}/${path})
    message(FATAL_ERROR "install test: ${PREFIX}/${path} was not installed")
  endif()
endfunction()

# Where the archives and the package went (GNUInstallDirs' choice for this build).
file(STRINGS ${BUILD_DIR}/CMakeCache.txt libdir_line REGEX "^CMAKE_INSTALL_LIBDIR:")
string(REGEX REPLACE "^[^=]*=" "" LIBDIR "${libdir_line}")
if(LIBDIR STREQUAL "")
  set(LIBDIR lib)
endif()

if(STEP STREQUAL "install")
  file(REMOVE_RECURSE ${PREFIX})
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX} --component library)
  foreach(path ${LIBDIR}/cmake/covernet/covernetConfig.cmake ${LIBDIR}/cmake/covernet/covernetConfigVersion.cmake
               ${LIBDIR}/cmake/covernet/covernetTargets.cmake ${LIBDIR}/pkgconfig/covernet.pc
               ${LIBDIR}/libcovernet_core.a ${LIBDIR}/libcovernet_trajset.a ${LIBDIR}/libcovernet_raster.a
               include/covernet/trajset/fixed_cover.hpp include/covernet/data/nuscenes/tables.hpp)
    expect_exists(${path})
  endforeach()
  # Not the library: the CLI's own code, the Python package.
  foreach(path ${LIBDIR}/libcovernet_cli_commands.a include/covernet/cli bin)
    if(EXISTS ${PREFIX}/${path})
      message(FATAL_ERROR "install test: ${PREFIX}/${path} is not part of the library component")
    endif()
  endforeach()
  file(GLOB python_dirs ${PREFIX}/${LIBDIR}/python*)
  if(python_dirs)
    message(FATAL_ERROR "install test: the library component installed the Python package: ${python_dirs}")
  endif()
  # detail/ folders are internals: installed only when an installed public header needs
  # one (covernet_install says so at configure time); then the consumer's all-headers
  # translation unit is what checks that they suffice.
  file(GLOB_RECURSE detail_headers RELATIVE ${PREFIX}/include ${PREFIX}/include/covernet/*/detail/*.hpp)
  if(detail_headers)
    message(STATUS "install test: detail headers installed (an installed header includes them): ${detail_headers}")
  endif()
  # The package must not point into the source or build tree.
  file(GLOB package_files ${PREFIX}/${LIBDIR}/cmake/covernet/*.cmake ${PREFIX}/${LIBDIR}/pkgconfig/covernet.pc)
  foreach(file IN LISTS package_files)
    file(READ ${file} text)
    foreach(tree ${SOURCE_DIR} ${BUILD_DIR})
      string(FIND "${text}" "${tree}/" at)
      if(NOT at EQUAL -1)
        message(FATAL_ERROR "install test: ${file} names a path in ${tree}")
      endif()
    endforeach()
  endforeach()
  message(STATUS "install test: ${PREFIX} holds the library")

elseif(STEP STREQUAL "cmake")
  set(consumer_build ${WORK_DIR}/consumer-cmake)
  file(REMOVE_RECURSE ${consumer_build})
  set(flags "")
  if(EXTRA_FLAGS)
    set(flags -DCMAKE_CXX_FLAGS=${EXTRA_FLAGS} -DCMAKE_EXE_LINKER_FLAGS=${EXTRA_FLAGS})
  endif()
  run(${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${consumer_build} -G ${GENERATOR}
      -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
      -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_PREFIX_PATH=${PREFIX}
      -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCOVERNET_CHECK_ALL_HEADERS=ON ${flags})
  # It must have found this install, not another covernet.
  file(STRINGS ${consumer_build}/CMakeCache.txt dir_line REGEX "^covernet_DIR:")
  string(REGEX REPLACE "^[^=]*=" "" found_dir "${dir_line}")
  file(REAL_PATH ${PREFIX}/${LIBDIR}/cmake/covernet expected_dir)
  file(REAL_PATH "${found_dir}" found_dir)
  if(NOT found_dir STREQUAL expected_dir)
    message(FATAL_ERROR "install test: the consumer found covernet in '${found_dir}', not in ${expected_dir}")
  endif()
  run(${CMAKE_COMMAND} --build ${consumer_build})
  run(${consumer_build}/consumer)

elseif(STEP STREQUAL "pkgconfig")
  if(NOT PKG_CONFIG)
    message(FATAL_ERROR "install test: pkg-config was not found when covernet was configured")
  endif()
  set(ENV{PKG_CONFIG_PATH} ${PREFIX}/${LIBDIR}/pkgconfig)
  run(${PKG_CONFIG} --modversion covernet)
  string(STRIP "${run_output}" version)
  if(NOT version STREQUAL VERSION)
    message(FATAL_ERROR "install test: covernet.pc says version '${version}', the project ${VERSION}")
  endif()
  run(${PKG_CONFIG} --cflags covernet)
  separate_arguments(cflags UNIX_COMMAND "${run_output}")
  run(${PKG_CONFIG} --libs --static covernet)
  separate_arguments(libs UNIX_COMMAND "${run_output}")
  separate_arguments(extra UNIX_COMMAND "${EXTRA_FLAGS}")
  set(consumer_build ${WORK_DIR}/consumer-pkgconfig)
  file(REMOVE_RECURSE ${consumer_build})
  file(MAKE_DIRECTORY ${consumer_build})
  run(${CXX_COMPILER} -std=c++20 -O1 ${extra} ${cflags} ${CONSUMER_DIR}/main.cpp -o ${consumer_build}/consumer ${libs})
  run(${consumer_build}/consumer)
  message(STATUS "install test: pkg-config covernet ${version}: built and ran the consumer")

else()
  message(FATAL_ERROR "install test: unknown STEP '${STEP}'")
endif()
