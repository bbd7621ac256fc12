covernet_library(core SOURCES progress.cpp safe_name.cpp)
