# The simulator, one target per concern, so that what needs no MuJoCo links none
# (cmake/DependencyRule.cmake): the head motion and the emulators run beside real hardware too.
# Every sub-target keeps the include path pettwin/sim/<header>.h.
add_subdirectory(motion)
add_subdirectory(twin)
add_subdirectory(emulators)
add_subdirectory(render)
