# Every supervisor fault injected on the simulated rig (in-process run_daemon), and SIGTERM on a
# real spray-rigd process.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()

spray_unit_test(spray_supervisor_faults_test
  SOURCES supervisor_faults_test.cpp
  LIBS spray_daemon spray_alloc_counter)
target_compile_definitions(spray_supervisor_faults_test PRIVATE
  SPRAY_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(TARGET spray-rigd)
  spray_unit_test(spray_sigterm_test
    SOURCES sigterm_test.cpp
    LIBS spray_drivers fmt::fmt)
  target_compile_definitions(spray_sigterm_test PRIVATE
    SPRAY_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPRAY_RIGD_BIN="$<TARGET_FILE:spray-rigd>")
  add_dependencies(spray_sigterm_test spray-rigd)
  target_include_directories(spray_sigterm_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endif()
