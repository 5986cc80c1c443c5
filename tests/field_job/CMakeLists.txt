# The field job in the simulator (spray-rigd --sim --job, in-process run_daemon) on the small
# fixture field of field/io/test/fixtures.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()
spray_closed_loop_test(field_job_sim_test SOURCES field_job_sim_test.cpp)
