add_executable(fk_benchmark fk_benchmark.cc)
target_link_libraries(fk_benchmark
  PRIVATE pettwin::estimator pettwin_test_support benchmark::benchmark pettwin::warnings)
target_compile_definitions(fk_benchmark PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")

# A short run in the test suite proves the benchmark still builds, runs and converges; the
# numbers that count come from a full run (docs/benchmarks.md).
add_test(NAME Benchmark.FkRunsAndConverges
  COMMAND fk_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.FkRunsAndConverges PROPERTIES LABELS unit
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED|did not converge")

add_executable(fk_workspace_study fk_workspace_study.cc)
target_link_libraries(fk_workspace_study PRIVATE pettwin::estimator pettwin::warnings)
target_compile_definitions(fk_workspace_study PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")

add_executable(twin_benchmark twin_benchmark.cc)
target_link_libraries(twin_benchmark PRIVATE pettwin::sim_twin benchmark::benchmark pettwin::warnings)
target_compile_definitions(twin_benchmark PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")
add_test(NAME Benchmark.TwinRuns COMMAND twin_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.TwinRuns PROPERTIES LABELS unit FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

add_executable(render_benchmark render_benchmark.cc)
target_link_libraries(render_benchmark PRIVATE pettwin::sim_render benchmark::benchmark pettwin::warnings)
target_compile_definitions(render_benchmark PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")
add_test(NAME Benchmark.RenderRuns COMMAND render_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.RenderRuns PROPERTIES LABELS unit FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

add_executable(fpga_benchmark fpga_benchmark.cc)
target_link_libraries(fpga_benchmark
  PRIVATE pettwin::sim_twin pettwin::sim_emulators pettwin::control benchmark::benchmark pettwin::warnings)
target_compile_definitions(fpga_benchmark PRIVATE PETTWIN_MODELS_DIR="${PETTWIN_MODELS_DIR}")
add_test(NAME Benchmark.FpgaLoopbackRuns COMMAND fpga_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.FpgaLoopbackRuns PROPERTIES LABELS unit
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

add_executable(ur_benchmark ur_benchmark.cc)
target_link_libraries(ur_benchmark PRIVATE pettwin::sim_twin pettwin::sim_emulators benchmark::benchmark pettwin::warnings)
add_test(NAME Benchmark.UrLoopbackRuns COMMAND ur_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.UrLoopbackRuns PROPERTIES LABELS unit
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")

add_executable(study_benchmark study_benchmark.cc)
target_link_libraries(study_benchmark PRIVATE pettwin::app benchmark::benchmark pettwin::warnings)
# The study's configuration is the app's, from the shipped scenario.
target_include_directories(study_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/app)
target_compile_definitions(study_benchmark
  PRIVATE PETTWIN_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
add_test(NAME Benchmark.PaperStudyRuns COMMAND study_benchmark --benchmark_min_time=0.01)
set_tests_properties(Benchmark.PaperStudyRuns PROPERTIES LABELS unit
  FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
