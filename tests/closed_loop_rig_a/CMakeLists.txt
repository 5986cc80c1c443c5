# Rig A closed loop on the simulated rig, in-process through run_daemon (simulated time): the
# shipped default against the benchmark targets, and the stability of paper 002's laws (§6).
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()

foreach(t rig_a_default rig_a_stability rig_a_sections rig_a_robustness rig_a_actuator
        rig_a_valve_monitor rig_a_section_valves)
  spray_closed_loop_test(${t}_test SOURCES ${t}_test.cpp)
endforeach()
