# The estimator runs unchanged on the twin and on the real rig: Eigen for the math, yaml-cpp
# (private) for the rig geometry file, and never MuJoCo (checked by cmake/DependencyRule.cmake).
add_library(pettwin_estimator
  src/clock_sync.cc
  src/encoder_conversion.cc
  src/fault_detection.cc
  src/forward_kinematics.cc
  src/fusion_filter.cc
  src/fusion_models.cc
  src/homing.cc
  src/inverse_kinematics.cc
  src/pose.cc
  src/pose_error.cc
  src/pose_estimator.cc
  src/registration.cc
  src/rig_analysis.cc
  src/rig_geometry.cc
  src/string_path.cc
)
add_library(pettwin::estimator ALIAS pettwin_estimator)
target_include_directories(pettwin_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pettwin_estimator
  PUBLIC Eigen3::Eigen
  PRIVATE pettwin::common pettwin::common_yaml yaml-cpp pettwin::warnings)
