# The daemon's memory with DDS on: a 6-s real-time run, max RSS asserted <= 20 MiB (issue 9),
# VmLck, thread stacks and sensor-to-command latency printed (ctest -L memory -V to see them).
# RESOURCE_LOCK rt: real-time runs are not run side by side.
# Not under a sanitizer: ASan's shadow memory and allocator are most of the RSS there (60 MB),
# and the daemon does not lock its memory in such a build (rt_setup).
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-rigd OR SPRAY_SANITIZE)
  return()
endif()
add_test(NAME memory_rss_dds_6s
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/memory_rss_test.py
                 --daemon $<TARGET_FILE:spray-rigd>
                 --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml --duration 6 --limit-kib 20480)
set_tests_properties(memory_rss_dds_6s PROPERTIES LABELS "memory;rt;dds" TIMEOUT 90
                     RESOURCE_LOCK "rt;dds")
