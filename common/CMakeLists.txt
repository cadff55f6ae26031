# What every layer may use: unit conversions, the atomic file writer, the bounded text-file reader
# and the POSIX socket plumbing the hardware clients and the emulators share. The standard library
# and POSIX only.
add_library(pettwin_common
  src/atomic_file.cc
  src/text_file.cc
  src/net.cc
)
add_library(pettwin::common ALIAS pettwin_common)
target_include_directories(pettwin_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pettwin_common PRIVATE pettwin::warnings)

# The one-document YAML loader of the project's file formats (scenarios, rigs, design specs):
# yaml-cpp, beside the rest of common so that a layer without YAML files does not link it.
add_library(pettwin_common_yaml src/yaml_document.cc)
add_library(pettwin::common_yaml ALIAS pettwin_common_yaml)
target_include_directories(pettwin_common_yaml PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pettwin_common_yaml PUBLIC yaml-cpp PRIVATE pettwin::warnings)
