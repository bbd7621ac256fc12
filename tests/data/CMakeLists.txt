covernet_test(data
  SOURCES agent_sample_test.cpp
          token_test.cpp
          json_records_test.cpp
          mapped_file_test.cpp
          tables_test.cpp
          predict_helper_test.cpp
          split_test.cpp
          arcline_test.cpp
          spatial_index_test.cpp
          map_expansion_test.cpp
          futures_test.cpp
          helper_json_test.cpp
          parser_fuzz_test.cpp
  DEPS covernet::data)
