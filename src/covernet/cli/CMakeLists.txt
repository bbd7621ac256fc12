# The CLI core, plus one <part>_commands.cpp for each optional module that was built
# (raster, train: libtorch, experiment); main.cpp registers those behind COVERNET_CLI_<PART>.
set(cli_sources output.cpp environment.cpp trajset_commands.cpp synth_commands.cpp nuscenes_commands.cpp predict_commands.cpp)
set(cli_deps covernet::config covernet::predict covernet::eval covernet::trajset covernet::synth covernet::viz covernet::data
  covernet::io nlohmann_json::nlohmann_json CLI11::CLI11 OpenMP::OpenMP_CXX)
set(cli_defs "")
foreach(part raster train experiment)
  if(TARGET covernet_${part} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}_commands.cpp)
    list(APPEND cli_sources ${part}_commands.cpp)
    list(APPEND cli_deps covernet::${part})
    string(TOUPPER ${part} part_upper)
    list(APPEND cli_defs COVERNET_CLI_${part_upper})
  endif()
endforeach()

covernet_library(cli_commands SOURCES ${cli_sources} DEPS ${cli_deps})
target_compile_definitions(covernet_cli_commands PUBLIC ${cli_defs})

add_executable(covernet main.cpp)
target_link_libraries(covernet PRIVATE covernet::cli_commands)
# The README promises build/covernet.
set_target_properties(covernet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
