covernet_library(core SOURCES progress.cpp)
