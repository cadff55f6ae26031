# The MuJoCo twin and its headless renderer (OSMesa, FFmpeg). Depends on the estimator's data
# types and the hardware interface; nothing in estimator/ or control/ may depend on this.
add_library(pettwin_sim
  src/encoder_model.cc
  src/fpga_emulator.cc
  src/gait_generator.cc
  src/head_motion.cc
  src/head_motion_import.cc
  src/head_motion_processing.cc
  src/head_motion_text.cc
  src/image.cc
  src/mujoco_model.cc
  src/renderer.cc
  src/ring_robot_model.cc
  src/rig_model.cc
  src/rig_twin.cc
  src/string_path_solver.cc
  src/twin_encoder_bus.cc
  src/twin_rig.cc
  src/ur3_error_model.cc
  src/ur_emulator.cc
  src/video_writer.cc
)
add_library(pettwin::sim ALIAS pettwin_sim)
target_include_directories(pettwin_sim
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pettwin_sim
  PUBLIC pettwin::estimator pettwin::hw mujoco::mujoco
  PRIVATE fmt::fmt PkgConfig::OSMESA PkgConfig::FFMPEG pettwin::warnings)
