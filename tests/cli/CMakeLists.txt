covernet_test(cli SOURCES trajset_commands_test.cpp synth_commands_test.cpp nuscenes_commands_test.cpp DEPS covernet::trajset covernet::viz nlohmann_json::nlohmann_json)
target_compile_definitions(cli_test PRIVATE COVERNET_CLI="$<TARGET_FILE:covernet>")
add_dependencies(cli_test covernet)
