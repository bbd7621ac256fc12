covernet_test(trajset
  SOURCES trajectory_set_test.cpp distance_test.cpp neighbor_index_test.cpp fixed_cover_test.cpp
          coverage_test.cpp set_io_test.cpp candidate_sampler_test.cpp
          bicycle_model_test.cpp control_profiles_test.cpp dynamic_set_test.cpp hybrid_set_test.cpp
          set_file_test.cpp set_fuzz_test.cpp profile_table_test.cpp profile_cover_test.cpp joint_cover_test.cpp
          generalization_test.cpp speed_conditioned_set_test.cpp augment_test.cpp refine_to_means_test.cpp
  DEPS covernet::trajset)
