covernet_test(core SOURCES progress_test.cpp DEPS covernet::core)
