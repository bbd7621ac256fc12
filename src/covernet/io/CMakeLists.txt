covernet_library(io SOURCES atomic_file.cpp npy.cpp pickle.cpp DEPS covernet::core)
