# Rig B closed loop on the simulated rig (paper 000), in-process through run_daemon (simulated
# time): config/rig-b.toml's gain-scheduled PI (000 Table 3) on step-rig-b, the tau_scale
# calibration against 000 Table 2, and the other laws that fit the time-proportioning valve.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()

spray_closed_loop_test(rig_b_closed_loop_test SOURCES rig_b_closed_loop_test.cpp)
