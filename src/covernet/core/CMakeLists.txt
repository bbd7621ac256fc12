covernet_library(core SOURCES machine.cpp progress.cpp safe_name.cpp tensor_memory.cpp)
