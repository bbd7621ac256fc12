covernet_test(predict
  SOURCES prediction_test.cpp physics_test.cpp submission_test.cpp submission_fuzz_test.cpp
  DEPS covernet::predict nlohmann_json::nlohmann_json)
