# One helper registers every GoogleTest target; labels keep the fast set fast:
#   unit      - single components
#   scenario  - whole CLI runs end to end
#   accuracy  - the paper study against its committed baseline (docs/paper-study.md)
#   slurm     - a real single-host Slurm cluster (needs root and slurm-wlm; skips otherwise)
function(pettwin_add_test name label)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${ARG_LIBS} pettwin::warnings)
  target_compile_definitions(${name} PRIVATE
    PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}"
    PETTWIN_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(pettwin_test_support INTERFACE)
target_include_directories(pettwin_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pettwin_test_support INTERFACE pettwin::common)

pettwin_add_test(common_tests unit
  SOURCES
    common/text_file_test.cc
    common/yaml_document_test.cc
  LIBS pettwin::common_yaml pettwin_test_support)

pettwin_add_test(estimator_tests unit
  SOURCES
    estimator/clock_sync_test.cc
    estimator/encoder_conversion_test.cc
    estimator/estimate_trust_test.cc
    estimator/fk_conditioning_test.cc
    estimator/forward_kinematics_test.cc
    estimator/fusion_filter_test.cc
    estimator/homing_test.cc
    estimator/inverse_kinematics_test.cc
    estimator/pose_error_test.cc
    estimator/pose_estimator_test.cc
    estimator/pose_test.cc
    estimator/registration_test.cc
    estimator/rig_analysis_test.cc
    estimator/rig_geometry_test.cc
    estimator/string_path_test.cc
  LIBS pettwin::estimator pettwin_test_support)

# The calibration library (Ceres) apart from the Eigen-only estimator.
pettwin_add_test(calibration_tests unit
  SOURCES
    calibration/calibrate_test.cc
    calibration/calibration_data_test.cc
    calibration/hand_eye_files_test.cc
    calibration/hand_eye_test.cc
    calibration/pose_design_test.cc
  LIBS pettwin::calibration pettwin_test_support yaml-cpp)

# The head-motion reference recordings sit beside the repository, never in it; the tests that need
# them skip when the folder is missing (a clean clone elsewhere).
get_filename_component(PETTWIN_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/head-motion"
                       ABSOLUTE)

add_subdirectory(app)
add_subdirectory(sim)

# The CI accuracy regression: the paper study against tests/data/accuracy_baseline.json; ctest
# --preset ci runs it (no label filter). scripts/update_accuracy_baseline.sh rewrites the file.
pettwin_add_test(accuracy_tests accuracy
  SOURCES accuracy/accuracy_regression_test.cc
  LIBS pettwin::app fmt::fmt nlohmann_json::nlohmann_json pettwin_test_support)
target_compile_definitions(accuracy_tests PRIVATE
  PETTWIN_ACCURACY_BASELINE="${CMAKE_CURRENT_SOURCE_DIR}/data/accuracy_baseline.json")
add_subdirectory(benchmarks)
add_subdirectory(soak)

# The layers of ARCHITECTURE.md at source level: no MuJoCo, OSMesa, FFmpeg or sim/ header in
# estimator/ or control/, and none of the first three in sim/motion or sim/emulators.
add_test(NAME DependencyRule.NoForbiddenInclude
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_dependency_rule.cmake)
set_tests_properties(DependencyRule.NoForbiddenInclude PROPERTIES LABELS unit)

# A real single-host Slurm cluster (scripts/slurm-local.sh): submit an 8-shard Monte Carlo, wait,
# merge, compare with the single-process run (docs/cluster.md). Skipped without root or slurm-wlm.
add_test(NAME Slurm.SubmitMergeMatchesSingleProcess
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/submit_test.sh $<TARGET_FILE:pettwin>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(Slurm.SubmitMergeMatchesSingleProcess PROPERTIES
  LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE)

pettwin_add_test(experiments_tests unit
  SOURCES
    experiments/bench_test.cc
    experiments/calibration_procedure_test.cc
    experiments/geometry_design_test.cc
    experiments/study_test.cc
    experiments/sweep_test.cc
    experiments/twin_setup_test.cc
    experiments/walk_fusion_test.cc
    experiments/walk_test.cc
  LIBS pettwin::experiments pettwin_test_support)

pettwin_add_test(imaging_tests unit
  SOURCES imaging/image_score_test.cc
  LIBS pettwin::imaging)

pettwin_add_test(hw_tests unit
  SOURCES
    hw/fpga_protocol_test.cc
    hw/fpga_udp_bus_test.cc
    hw/ndi_protocol_test.cc
    hw/raw_log_test.cc
    hw/ur_kinematics_test.cc
    hw/ur_realtime_test.cc
  LIBS pettwin::hw pettwin_test_support)

pettwin_add_test(control_tests unit
  SOURCES
    control/homing_procedure_test.cc
    control/motion_predictor_test.cc
    control/safety_monitor_test.cc
  LIBS pettwin::control pettwin_test_support)

# libFuzzer targets, on request and with clang only (scripts/fuzz.sh).
if(PETTWIN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PETTWIN_FUZZ=ON needs clang: use scripts/fuzz.sh (the fuzz preset)")
  endif()
  add_subdirectory(fuzz)
endif()
