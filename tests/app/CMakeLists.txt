pettwin_add_test(app_tests scenario
  SOURCES
    emulate_command_test.cc
    model_command_test.cc
    run_command_test.cc
    scenario_test.cc
    solve_command_test.cc
  LIBS pettwin::app nlohmann_json::nlohmann_json pettwin_test_support)
target_compile_definitions(app_tests PRIVATE PETTWIN_CLI="$<TARGET_FILE:pettwin>")
add_dependencies(app_tests pettwin)
