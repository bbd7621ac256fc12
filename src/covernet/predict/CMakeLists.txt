covernet_library(predict
  SOURCES prediction.cpp physics.cpp submission.cpp
  DEPS covernet::core covernet::io covernet::geometry covernet::data nlohmann_json::nlohmann_json)
