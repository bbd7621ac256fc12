covernet_test(geometry SOURCES pose2_test.cpp quaternion_test.cpp frames_test.cpp
  DEPS covernet::geometry nlohmann_json::nlohmann_json)
