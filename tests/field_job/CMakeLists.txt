# The field job in the simulator (spray-rigd --sim --job, in-process run_daemon) on the small
# fixture field of field/io/test/fixtures.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon)
  return()
endif()
spray_closed_loop_test(field_job_sim_test SOURCES field_job_sim_test.cpp)
# --record: the as-applied GeoPackage of the field job, its job record and resume.
spray_closed_loop_test(field_job_record_test SOURCES field_job_record_test.cpp)
if(TARGET field_job_record_test)
  find_package(SQLite3 REQUIRED)
  target_link_libraries(field_job_record_test PRIVATE SQLite::SQLite3 spray_record)
endif()
