covernet_test(experiment
  SOURCES config_test.cpp config_fuzz_test.cpp stage_test.cpp experiment_test.cpp report_test.cpp init_from_test.cpp
  DEPS covernet::experiment nlohmann_json::nlohmann_json)

# `covernet experiment` end to end through the binary: a test binary of its own.
covernet_test(experiment_cli SOURCES cli_test.cpp DEPS covernet::experiment nlohmann_json::nlohmann_json)
target_compile_definitions(experiment_cli_test PRIVATE COVERNET_CLI="$<TARGET_FILE:covernet>")
add_dependencies(experiment_cli_test covernet)
