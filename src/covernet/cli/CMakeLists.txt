covernet_library(cli_commands SOURCES output.cpp trajset_commands.cpp synth_commands.cpp nuscenes_commands.cpp predict_commands.cpp
  DEPS covernet::predict covernet::eval covernet::trajset covernet::synth covernet::viz covernet::data covernet::io nlohmann_json::nlohmann_json CLI11::CLI11 OpenMP::OpenMP_CXX)

add_executable(covernet main.cpp)
target_link_libraries(covernet PRIVATE covernet::cli_commands)
# The README promises build/covernet.
set_target_properties(covernet PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
