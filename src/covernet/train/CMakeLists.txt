# Training (libtorch): config, loader (torch-free), checkpoints, c10d Gloo data
# parallelism, the trainer and the learned Predictor. The model and raster modules are
# linked when they are built; the loader, checkpoint and trainer cores need neither (the
# trainer takes the model factory and the raster source as values, for tests).
# zlib: the checkpoint's zip entries are checked (CRC-32, inflate) before libtorch reads them.
find_package(ZLIB REQUIRED)
set(train_deps ZLIB::ZLIB covernet::config covernet::predict covernet::eval covernet::data covernet::geometry covernet::io
  covernet::core nlohmann_json::nlohmann_json Threads::Threads ${TORCH_LIBRARIES})
foreach(dep model raster)
  if(TARGET covernet_${dep})
    list(APPEND train_deps covernet::${dep})
  endif()
endforeach()
covernet_library(train
  SOURCES loader.cpp checkpoint.cpp distributed.cpp device.cpp memory_plan.cpp trainer.cpp predictor.cpp train.cpp
  DEPS ${train_deps})
target_include_directories(covernet_train SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
# libtorch's headers cost ~30 s per translation unit; compile them once per target.
target_precompile_headers(covernet_train PRIVATE <torch/torch.h>)
