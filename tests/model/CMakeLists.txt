covernet_test(model
  SOURCES state_dict_test.cpp backbone_test.cpp model_inputs_test.cpp matching_test.cpp trajectory_model_test.cpp
          activation_memory_test.cpp physics_element_test.cpp
  DEPS covernet::model covernet::predict covernet::geometry)
target_include_directories(model_test SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
