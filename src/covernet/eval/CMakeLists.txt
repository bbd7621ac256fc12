# OpenCV: fill_poly_window draws with OpenCV's own LineIterator and clipLine, as the
# devkit's cv2.fillPoly does.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
covernet_library(eval
  SOURCES metrics.cpp smoothing_spline.cpp off_road.cpp polygon_drivable_area.cpp
          fill_poly_window.cpp tiled_drivable_area.cpp evaluate.cpp run_predictor.cpp bootstrap.cpp
          on_road_first.cpp on_road_set.cpp
  DEPS covernet::core covernet::io covernet::data covernet::predict covernet::trajset nlohmann_json::nlohmann_json
       opencv_core opencv_imgproc)
target_include_directories(covernet_eval SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
