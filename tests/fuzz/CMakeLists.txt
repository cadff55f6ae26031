# libFuzzer targets (clang only): scripts/fuzz.sh builds them with the fuzz preset and runs them.
# NAME_fuzz is the target; NAME_seeds, where there is one, writes a seed corpus built by the
# library (scripts/fuzz.sh adds the shipped files where the input is one).
function(pettwin_add_fuzz name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name}_fuzz ${name}_fuzz.cc)
  target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name}_fuzz PRIVATE ${ARG_LIBS} pettwin::warnings)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_seeds.cc)
    add_executable(${name}_seeds ${name}_seeds.cc)
    target_link_libraries(${name}_seeds PRIVATE ${ARG_LIBS} pettwin::warnings)
  endif()
endfunction()

pettwin_add_fuzz(fpga_decoders LIBS pettwin::hw)
pettwin_add_fuzz(ur_realtime LIBS pettwin::hw)
pettwin_add_fuzz(ndi_replies LIBS pettwin::hw)
pettwin_add_fuzz(rig_geometry LIBS pettwin::estimator)
pettwin_add_fuzz(calibration_data LIBS pettwin::calibration)
pettwin_add_fuzz(hand_eye_data LIBS pettwin::calibration)
pettwin_add_fuzz(head_motion LIBS pettwin::sim_motion pettwin_test_support fmt::fmt)
pettwin_add_fuzz(scenario LIBS pettwin::app)
