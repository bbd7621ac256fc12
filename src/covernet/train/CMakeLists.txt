# Training (libtorch): config, loader (torch-free), checkpoints, c10d Gloo data
# parallelism, the trainer and the learned Predictor. The model and raster modules are
# linked when they are built; the loader, checkpoint and trainer cores need neither (the
# trainer takes the model factory and the raster source as values, for tests).
# zlib: the checkpoint's zip entries are checked (CRC-32, inflate) before libtorch reads them.
find_package(ZLIB REQUIRED)
# OpenCV: the training augmentation warps rasters with cv::warpAffine (augmentation.cpp).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
set(train_deps ZLIB::ZLIB covernet::config covernet::predict covernet::eval covernet::data covernet::geometry covernet::io
  covernet::core nlohmann_json::nlohmann_json Threads::Threads opencv_core opencv_imgproc ${TORCH_LIBRARIES})
foreach(dep model raster)
  if(TARGET covernet_${dep})
    list(APPEND train_deps covernet::${dep})
  endif()
endforeach()
covernet_library(train
  SOURCES loader.cpp checkpoint.cpp distributed.cpp device.cpp memory_plan.cpp trainer.cpp init_weights.cpp augmentation.cpp predictor.cpp inference.cpp train.cpp
  DEPS ${train_deps})
target_include_directories(covernet_train SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
target_include_directories(covernet_train SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# libtorch's headers cost ~30 s per translation unit; compile them once per target.
target_precompile_headers(covernet_train PRIVATE <torch/torch.h>)

# NCCL for CUDA process groups (distributed.cpp), only where this libtorch has it: a CUDA
# build (CAFFE2_USE_CUDA, from TorchConfig) whose ProcessGroupNCCL compiles and links.
# Debian's CPU libtorch ships the header but not the code, and skips the check entirely.
set(COVERNET_TORCH_NCCL OFF)
if(CAFFE2_USE_CUDA)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_INCLUDES ${TORCH_INCLUDE_DIRS})
  set(CMAKE_REQUIRED_LIBRARIES ${TORCH_LIBRARIES})
  set(CMAKE_REQUIRED_DEFINITIONS -DUSE_C10D_NCCL)
  check_cxx_source_compiles([=[
    #include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
    int main() { return c10d::ProcessGroupNCCL::Options::create() ? 0 : 1; }
  ]=] COVERNET_TORCH_HAS_NCCL)
  unset(CMAKE_REQUIRED_INCLUDES)
  unset(CMAKE_REQUIRED_LIBRARIES)
  unset(CMAKE_REQUIRED_DEFINITIONS)
  if(COVERNET_TORCH_HAS_NCCL)
    set(COVERNET_TORCH_NCCL ON)
    target_compile_definitions(covernet_train PRIVATE USE_C10D_NCCL COVERNET_WITH_NCCL)
  endif()
endif()
if(COVERNET_TORCH_NCCL)
  message(STATUS "covernet: c10d process groups: NCCL on CUDA, Gloo otherwise")
else()
  message(STATUS "covernet: c10d process groups: Gloo (this libtorch has no NCCL)")
endif()
