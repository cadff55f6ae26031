# libFuzzer targets (clang only): scripts/fuzz.sh builds them with the fuzz preset and runs them.
add_executable(fpga_decoders_fuzz fpga_decoders_fuzz.cc)
target_compile_options(fpga_decoders_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(fpga_decoders_fuzz PRIVATE -fsanitize=fuzzer)
target_link_libraries(fpga_decoders_fuzz PRIVATE pettwin::hw pettwin::warnings)

add_executable(fpga_decoders_seeds fpga_decoders_seeds.cc)
target_link_libraries(fpga_decoders_seeds PRIVATE pettwin::hw pettwin::warnings)
