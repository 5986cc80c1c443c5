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
# Two sprayers, one field: two spray-rigd-field processes sharing coverage over DDS.
spray_closed_loop_test(field_two_rigs_test SOURCES field_two_rigs_test.cpp)
if(TARGET field_two_rigs_test AND TARGET spray-rigd-field)
  target_compile_definitions(field_two_rigs_test PRIVATE SPRAY_RIGD_FIELD="$<TARGET_FILE:spray-rigd-field>")
  add_dependencies(field_two_rigs_test spray-rigd-field)
endif()
