# Pictures of the twin: the headless renderer (OSMesa), the PNG codec and the MP4 writer
# (FFmpeg), and the recorder that turns a run loop into a video.
add_library(pettwin_sim_render
  src/image.cc
  src/renderer.cc
  src/video_recorder.cc
  src/video_writer.cc
)
add_library(pettwin::sim_render ALIAS pettwin_sim_render)
target_include_directories(pettwin_sim_render
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pettwin_sim_render
  PUBLIC pettwin::sim_twin
  PRIVATE pettwin::common pettwin::estimator fmt::fmt PkgConfig::OSMESA PkgConfig::FFMPEG
          pettwin::warnings)
