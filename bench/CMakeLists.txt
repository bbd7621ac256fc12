add_executable(trajset_bench trajset_bench.cpp)
target_link_libraries(trajset_bench PRIVATE covernet::trajset)
target_compile_definitions(trajset_bench PRIVATE
  COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}" COVERNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(nuscenes_bench nuscenes_bench.cpp)
target_link_libraries(nuscenes_bench PRIVATE covernet::data)
target_compile_definitions(nuscenes_bench PRIVATE COVERNET_SHARED_DATA="${COVERNET_SHARED_DATA}")
