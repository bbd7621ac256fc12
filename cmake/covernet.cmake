# covernet_library(NAME SOURCES ... DEPS ...): a module library covernet_<NAME>.
function(covernet_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(covernet_${name} STATIC ${ARG_SOURCES})
  target_include_directories(covernet_${name} PUBLIC ${COVERNET_INCLUDE_ROOT})
  target_link_libraries(covernet_${name} PUBLIC ${ARG_DEPS})
  add_library(covernet::${name} ALIAS covernet_${name})
endfunction()

# covernet_test(MODULE SOURCES ... DEPS ...): one GoogleTest binary per module,
# registered with CTest test by test. COVERNET_SHARED_DATA points the tests at
# ../shared/data (tests that need it skip with a message when it is absent).
function(covernet_test module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(target ${module}_test)
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}"
    COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
