covernet_test(core SOURCES error_test.cpp even_spread_test.cpp machine_test.cpp progress_test.cpp safe_name_test.cpp
                    tensor_memory_test.cpp DEPS covernet::core)
