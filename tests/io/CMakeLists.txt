covernet_test(io SOURCES npy_test.cpp mapped_npy_test.cpp bulk_write_test.cpp pickle_test.cpp atomic_file_test.cpp json_file_test.cpp parser_fuzz_test.cpp DEPS covernet::io)
