# Speed fusion on the simulated Rig A, in-process through run_daemon (simulated time): the field
# pass with wheel slip, wheel only / + radar / + GNSS, a radar dropout, a wheel spin, and the
# wheel calibration run.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()

spray_closed_loop_test(speed_fusion_closed_loop_test SOURCES speed_fusion_closed_loop_test.cpp)
