covernet_library(io SOURCES atomic_file.cpp npy.cpp mapped_npy.cpp bulk_write.cpp pickle.cpp json_file.cpp DEPS covernet::core nlohmann_json::nlohmann_json)
