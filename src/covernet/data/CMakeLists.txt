covernet_library(data
  SOURCES agent_sample.cpp
  DEPS covernet::core covernet::io covernet::geometry nlohmann_json::nlohmann_json)
