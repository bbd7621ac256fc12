covernet_library(data
  SOURCES agent_sample.cpp
          nuscenes/token.cpp
          nuscenes/mapped_file.cpp
          nuscenes/json_records.cpp
          nuscenes/tables.cpp
          nuscenes/predict_helper.cpp
          nuscenes/split.cpp
          nuscenes/official_splits.cpp
          nuscenes/helper_json.cpp
          nuscenes/arcline.cpp
          nuscenes/spatial_index.cpp
          nuscenes/map_expansion.cpp
          nuscenes/futures.cpp
          nuscenes/split_samples.cpp
  DEPS covernet::core covernet::io covernet::geometry nlohmann_json::nlohmann_json)
