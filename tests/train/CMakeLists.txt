# The training tests: a tiny model on 3x32x32 synthetic rasters (tiny_model.hpp), so the
# whole binary runs in seconds. process_test.cpp runs train_driver as separate processes
# (SIGKILL and resume, the RUN_DIR lock, 2 ranks over c10d Gloo on 127.0.0.1).
add_executable(train_driver train_driver.cpp)
target_link_libraries(train_driver PRIVATE covernet::train)

set(train_test_sources loader_test.cpp checkpoint_test.cpp checkpoint_fuzz_test.cpp trainer_test.cpp predictor_test.cpp process_test.cpp
  device_test.cpp memory_plan_test.cpp inference_test.cpp init_weights_test.cpp augmentation_test.cpp physics_element_test.cpp)
covernet_test(train SOURCES ${train_test_sources} DEPS covernet::train covernet::synth)
target_compile_definitions(train_test PRIVATE COVERNET_TRAIN_DRIVER="$<TARGET_FILE:train_driver>")
add_dependencies(train_test train_driver)

# `covernet train` / `covernet predict --model` end to end (needs the CLI, the raster and
# model modules): a binary of its own so that the tests above build without the CLI.
if(TARGET covernet AND TARGET covernet_model AND TARGET covernet_raster)
  covernet_test(train_cli SOURCES cli_test.cpp DEPS covernet::synth covernet::io nlohmann_json::nlohmann_json)
  target_compile_definitions(train_cli_test PRIVATE COVERNET_CLI="$<TARGET_FILE:covernet>")
  add_dependencies(train_cli_test covernet)
endif()
target_precompile_headers(train_test PRIVATE <torch/torch.h>)
