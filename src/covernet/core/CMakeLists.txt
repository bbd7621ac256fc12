covernet_library(core SOURCES progress.cpp safe_name.cpp tensor_memory.cpp)
