covernet_library(eval
  SOURCES metrics.cpp smoothing_spline.cpp off_road.cpp polygon_drivable_area.cpp evaluate.cpp run_predictor.cpp bootstrap.cpp
  DEPS covernet::core covernet::io covernet::data covernet::predict nlohmann_json::nlohmann_json)
