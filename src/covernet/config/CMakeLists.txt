# Typed, torch-free configs: the strict JSON-object reader, the kinds (enums), the model
# and training configs and the distributed environment. Every build has them, so a config
# is validated when it loads, whether or not this build can train.
covernet_library(config
  SOURCES json_reader.cpp kinds.cpp model_config.cpp train_config.cpp init_config.cpp augmentation_config.cpp splits.cpp distributed_env.cpp
  DEPS covernet::core covernet::io covernet::data covernet::trajset covernet::raster nlohmann_json::nlohmann_json)
