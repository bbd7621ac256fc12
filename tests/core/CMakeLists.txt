covernet_test(core SOURCES progress_test.cpp safe_name_test.cpp DEPS covernet::core)
