# spray-record: the as-applied writer (a thread off the loop, fed through an SPSC queue), the job
# record, ISOXML export, and the crash test that SIGKILLs it.
if(NOT TARGET spray_record)
  message(STATUS "spray-record: skipped (add 'record' to SPRAY_COMPONENTS)")
  return()
endif()
add_executable(spray-record app/spray_record_main.cpp)
spray_warnings(spray-record)
target_link_libraries(spray-record PRIVATE spray_record CLI11::CLI11 fmt::fmt Threads::Threads)
install(TARGETS spray-record RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(SPRAY_BUILD_TESTS)
  find_package(SQLite3 REQUIRED)
  # 20 SIGKILLs of a running spray-record, each followed by a restart on the same job; prints figures.
  add_executable(spray_record_crash_test test/spray_record_crash_test.cpp)
  spray_warnings(spray_record_crash_test)
  target_link_libraries(spray_record_crash_test PRIVATE spray_record SQLite::SQLite3 fmt::fmt)
  add_test(NAME spray_record_crash_test
           COMMAND spray_record_crash_test $<TARGET_FILE:spray-record> ${PROJECT_SOURCE_DIR}/config/jobs/demo-job.toml)
  set_tests_properties(spray_record_crash_test PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()

# spray-sync: forwards the GeoPackage to the farm's PostgreSQL + PostGIS, resumable and idempotent.
add_executable(spray-sync app/spray_sync_main.cpp)
spray_warnings(spray-sync)
target_link_libraries(spray-sync PRIVATE spray_record CLI11::CLI11 fmt::fmt)
install(TARGETS spray-sync RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
