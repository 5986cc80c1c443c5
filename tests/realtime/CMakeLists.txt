# The daemon on the wall clock for 10 s: behaviour asserted, latency/CPU/RSS printed
# (ctest -L rt -V to see them). RESOURCE_LOCK rt: real-time runs are not run side by side.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-rigd)
  return()
endif()
add_test(NAME rt_report_10s
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/rt_report_test.py
                 --daemon $<TARGET_FILE:spray-rigd>
                 --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml --duration 10)
set_tests_properties(rt_report_10s PROPERTIES LABELS rt TIMEOUT 90 RESOURCE_LOCK rt)
