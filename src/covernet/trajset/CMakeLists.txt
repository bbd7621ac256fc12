covernet_library(trajset
  SOURCES trajectory_set.cpp distance.cpp fixed_cover.cpp coverage.cpp set_io.cpp candidate_sampler.cpp
          bicycle_model.cpp control_profiles.cpp dynamic_set.cpp hybrid_set.cpp set_file.cpp generalization.cpp speed_conditioned_set.cpp augment.cpp
          refine_to_means.cpp
          detail/neighbor_index.cpp detail/profile_table.cpp detail/profile_cover.cpp detail/joint_cover.cpp
  DEPS covernet::core covernet::io OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
