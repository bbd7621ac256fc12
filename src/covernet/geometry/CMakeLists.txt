covernet_library(geometry SOURCES pose2.cpp quaternion.cpp frames.cpp)
