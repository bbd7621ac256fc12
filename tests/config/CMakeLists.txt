covernet_test(config
  SOURCES json_reader_test.cpp kinds_test.cpp model_config_test.cpp train_config_test.cpp init_config_test.cpp train_config_fuzz_test.cpp splits_test.cpp
          distributed_env_test.cpp augmentation_config_test.cpp
  DEPS covernet::config)
