# The installed library seen from outside (docs/library.md): install this build's
# `library` component into a prefix under the build folder, then build and run
# tests/install/consumer against it, once through find_package(covernet) and once through
# pkg-config. The three tests share the install as a CTest fixture.
set(install_prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(install_script ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
# A sanitizer build's archives need the sanitizer runtime in whatever links them.
set(install_flags "")
if(COVERNET_SANITIZE)
  set(install_flags "-fsanitize=address,undefined")
endif()
set(install_args
  -DBUILD_DIR=${PROJECT_BINARY_DIR}
  -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DPREFIX=${install_prefix}
  -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
  -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
  -DGENERATOR=${CMAKE_GENERATOR}
  -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
  -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
  -DVERSION=${PROJECT_VERSION}
  -DEXTRA_FLAGS=${install_flags}
  -DPKG_CONFIG=${PKG_CONFIG_EXECUTABLE})

add_test(NAME install_tree COMMAND ${CMAKE_COMMAND} -DSTEP=install ${install_args} -P ${install_script})
add_test(NAME install_cmake_consumer COMMAND ${CMAKE_COMMAND} -DSTEP=cmake ${install_args} -P ${install_script})
add_test(NAME install_pkgconfig_consumer COMMAND ${CMAKE_COMMAND} -DSTEP=pkgconfig ${install_args} -P ${install_script})
set_tests_properties(install_tree PROPERTIES FIXTURES_SETUP covernet_installed TIMEOUT 120)
set_tests_properties(install_cmake_consumer install_pkgconfig_consumer PROPERTIES
  FIXTURES_REQUIRED covernet_installed TIMEOUT 300)
