covernet_library(trajset
  SOURCES trajectory_set.cpp distance.cpp neighbor_index.cpp fixed_cover.cpp coverage.cpp set_io.cpp candidate_sampler.cpp
  DEPS covernet::core covernet::io OpenMP::OpenMP_CXX)
