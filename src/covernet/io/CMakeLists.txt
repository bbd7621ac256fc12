covernet_library(io SOURCES atomic_file.cpp npy.cpp pickle.cpp json_file.cpp DEPS covernet::core nlohmann_json::nlohmann_json)
