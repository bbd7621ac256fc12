# The paper's study end to end (covernet experiment). Builds without libtorch: the
# learned stages (train/, model/) compile in only when covernet_train exists. The
# example pictures (Fig. 4) show the input raster.
covernet_library(experiment
  SOURCES config.cpp stage.cpp learned.cpp report.cpp experiment.cpp
  DEPS covernet::config covernet::synth covernet::data covernet::trajset covernet::predict covernet::eval covernet::viz
       covernet::raster covernet::io covernet::core covernet::geometry nlohmann_json::nlohmann_json)
if(TARGET covernet_train)
  target_link_libraries(covernet_experiment PUBLIC covernet::train)
  if(TARGET covernet_model)
    target_link_libraries(covernet_experiment PUBLIC covernet::model)
  endif()
  target_compile_definitions(covernet_experiment PRIVATE COVERNET_EXPERIMENT_WITH_TRAIN)
endif()
