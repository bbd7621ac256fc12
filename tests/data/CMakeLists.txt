covernet_test(data SOURCES agent_sample_test.cpp DEPS covernet::data)
