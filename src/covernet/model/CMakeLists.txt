covernet_library(model
  SOURCES state_dict.cpp backbone.cpp model_inputs.cpp matching.cpp trajectory_model.cpp physics_element.cpp activation_memory.cpp
          allocation_counter.cpp
  DEPS covernet::config covernet::trajset covernet::io covernet::data covernet::predict ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
target_include_directories(covernet_model SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
