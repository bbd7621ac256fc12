find_package(OpenCV REQUIRED COMPONENTS core imgproc)  # the reference fillPoly of fill_poly_window_test
covernet_test(eval
  SOURCES metrics_test.cpp smoothing_spline_test.cpp off_road_test.cpp polygon_drivable_area_test.cpp
          fill_poly_window_test.cpp tiled_drivable_area_test.cpp
          evaluate_test.cpp bootstrap_test.cpp on_road_first_test.cpp on_road_set_test.cpp
  DEPS covernet::eval covernet::predict covernet::data covernet::trajset nlohmann_json::nlohmann_json opencv_core opencv_imgproc)
target_include_directories(eval_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# `covernet predict` / `covernet evaluate` end to end: a binary of its own, so that the
# library tests above build without the whole CLI.
covernet_test(eval_cli SOURCES cli_test.cpp DEPS covernet::eval covernet::predict nlohmann_json::nlohmann_json)
target_compile_definitions(eval_cli_test PRIVATE COVERNET_CLI="$<TARGET_FILE:covernet>")
add_dependencies(eval_cli_test covernet)
