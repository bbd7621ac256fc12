add_executable(trajset_bench trajset_bench.cpp)
target_link_libraries(trajset_bench PRIVATE covernet::trajset)
target_compile_definitions(trajset_bench PRIVATE
  COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(nuscenes_bench nuscenes_bench.cpp)
target_link_libraries(nuscenes_bench PRIVATE covernet::data)
# bench/devkit_load.py is run from the source tree (--devkit).
target_compile_definitions(nuscenes_bench PRIVATE
  COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Benchmarks of optional modules, built when their module is.
if(TARGET covernet_raster AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/raster_bench.cpp)
  add_executable(raster_bench raster_bench.cpp raster_bulk_bench.cpp)
  target_link_libraries(raster_bench PRIVATE covernet::raster covernet::data nlohmann_json::nlohmann_json)
  target_compile_definitions(raster_bench PRIVATE
    COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
if(TARGET covernet_train AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/train_bench.cpp)
  add_executable(train_bench train_bench.cpp)
  target_link_libraries(train_bench PRIVATE covernet::train covernet::model)
  target_compile_definitions(train_bench PRIVATE
    COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The training augmentation's warp against the render (needs the raster module too).
  if(TARGET covernet_raster)
    add_executable(augment_bench augment_bench.cpp)
    target_link_libraries(augment_bench PRIVATE covernet::train covernet::raster opencv_core nlohmann_json::nlohmann_json)
    target_compile_definitions(augment_bench PRIVATE COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}")
  endif()
  # One CoverNet step on a device, C++ against PyTorch-Python (scripts/gpu-check).
  add_executable(step_bench step_bench.cpp)
  target_link_libraries(step_bench PRIVATE covernet::train covernet::model covernet::io nlohmann_json::nlohmann_json)
  target_compile_definitions(step_bench PRIVATE COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_executable(inference_bench inference_bench.cpp)
  target_link_libraries(inference_bench PRIVATE covernet::train covernet::model)
  target_compile_definitions(inference_bench PRIVATE
    COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# OffRoadRate: the exact tiled mask against the polygon test and the devkit itself.
add_executable(off_road_bench off_road_bench.cpp)
target_link_libraries(off_road_bench PRIVATE covernet::eval)
target_compile_definitions(off_road_bench PRIVATE
  COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
