# The pettwin CLI: a thin main over a library of commands, so the commands are testable.
add_library(pettwin_app
  src/calibrate_command.cc
  src/calibration_scenario.cc
  src/cli.cc
  src/cli_cluster.cc
  src/clock_sync_report.cc
  src/design_command.cc
  src/design_spec.cc
  src/emulate_command.cc
  src/export/bids.cc
  src/export/castor.cc
  src/export/export.cc
  src/export/export_command.cc
  src/export/motion_track.cc
  src/export/stir.cc
  src/export/yrt.cc
  src/fusion_report.cc
  src/hardware_backends.cc
  src/hil_loopback.cc
  src/gnuplot.cc
  src/hand_eye_command.cc
  src/image_report.cc
  src/import_command.cc
  src/merge_command.cc
  src/model_commands.cc
  src/output_files.cc
  src/render_command.cc
  src/run_command.cc
  src/run_folder.cc
  src/run_logs.cc
  src/scenario.cc
  src/scenario_keys.cc
  src/string_faults.cc
  src/scenario_checks.cc
  src/shard_folders.cc
  src/solve_command.cc
  src/study_command.cc
  src/study_report.cc
  src/study_runs.cc
  src/submit_command.cc
  src/sweep_command.cc
  src/run_identity.cc
  src/twin_setup.cc
  src/walk_command.cc
)
add_library(pettwin::app ALIAS pettwin_app)
target_include_directories(pettwin_app
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pettwin_app PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")
target_link_libraries(pettwin_app
  PUBLIC pettwin::experiments
  PRIVATE pettwin::common pettwin::common_yaml CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json yaml-cpp pettwin::warnings)

add_executable(pettwin main.cc)
target_link_libraries(pettwin PRIVATE pettwin::app pettwin::warnings)
