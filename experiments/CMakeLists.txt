# Every scenario kind as a function: a typed config in, a result struct out, with progress and
# cancellation callbacks (docs/architecture.md). No CLI and no file formats: app/ maps scenario
# files to these configs and writes the reports. Never depends on app/ (DependencyRule.cmake).
add_library(pettwin_experiments
  src/bench.cc
  src/calibration_poses.cc
  src/calibration_procedure.cc
  src/calibration_recording.cc
  src/calibration_scoring.cc
  src/geometry_design.cc
  src/geometry_design_config.cc
  src/hil_loopback.cc
  src/ideal_sweep.cc
  src/pose_sets.cc
  src/seeds.cc
  src/shard.cc
  src/study.cc
  src/study_monte_carlo.cc
  src/sweep.cc
  src/twin_setup.cc
  src/twin_sweep.cc
  src/walk.cc
  src/walk_fusion.cc
  src/walk_backends.cc
  src/walk_clock_sync.cc
)
add_library(pettwin::experiments ALIAS pettwin_experiments)
target_include_directories(pettwin_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pettwin_experiments
  PUBLIC pettwin::estimator pettwin::calibration pettwin::control pettwin::hw pettwin::sim_twin
         pettwin::sim_emulators pettwin::sim_render pettwin::sim_motion pettwin::imaging
  PRIVATE pettwin::common fmt::fmt pettwin::warnings)
