# Procedures and control that run unchanged on the twin and on the real rig: estimator and the
# hardware interfaces only, never MuJoCo (cmake/DependencyRule.cmake).
add_library(pettwin_control
  src/homing_procedure.cc
  src/motion_predictor.cc
  src/ring_compensation.cc
  src/safety_monitor.cc
)
add_library(pettwin::control ALIAS pettwin_control)
target_include_directories(pettwin_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pettwin_control
  PUBLIC pettwin::common pettwin::estimator pettwin::hw
  PRIVATE fmt::fmt pettwin::warnings)
