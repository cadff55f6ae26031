pettwin_add_test(app_tests scenario
  SOURCES
    calibration_command_test.cc
    clock_sync_test.cc
    design_command_test.cc
    emulate_command_test.cc
    export_castor_test.cc
    export_command_test.cc
    export_stir_bids_test.cc
    export_walk_test.cc
    export_yrt_test.cc
    fusion_walk_test.cc
    hand_eye_command_test.cc
    hil_test.cc
    hostile_input_test.cc
    import_c3d_test.cc
    import_command_test.cc
    model_command_test.cc
    redundant_rig_test.cc
    paper_study_test.cc
    render_command_test.cc
    run_command_test.cc
    run_output_test.cc
    stop_signal_test.cc
    shard_merge_test.cc
    sweep_submit_test.cc
    scenario_test.cc
    solve_command_test.cc
    walk_test.cc
  LIBS pettwin::app fmt::fmt nlohmann_json::nlohmann_json PkgConfig::FFMPEG pettwin_test_support
    yaml-cpp)
target_compile_definitions(app_tests PRIVATE
  PETTWIN_CLI="$<TARGET_FILE:pettwin>"
  PETTWIN_SHARED_DATA_DIR="${PETTWIN_SHARED_DATA_DIR}")
# The bench test reaches the app's private twin setup.
target_include_directories(app_tests PRIVATE ${PROJECT_SOURCE_DIR}/app)
add_dependencies(app_tests pettwin)
