# Fuzzy gain-scheduled PID against PID on the simulated Rig A (paper 001 Table 3), in-process
# through run_daemon (simulated time). Reuses the closed-loop run helper of closed_loop_rig_a.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()

spray_closed_loop_test(fuzzy_vs_pid_test SOURCES fuzzy_vs_pid_test.cpp)
