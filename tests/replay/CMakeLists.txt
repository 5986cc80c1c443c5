# Record a simulated run as a candump log, replay it offline, and require the replay to command
# exactly what the live run commanded (issue 3). In-process through run_daemon, plus the CLI.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_daemon OR NOT TARGET spray-rigd)
  return()
endif()
spray_unit_test(replay_round_trip_test SOURCES replay_round_trip_test.cpp
                LIBS spray_daemon spray_alloc_counter)
target_compile_definitions(replay_round_trip_test PRIVATE
                           SPRAY_RIGD_BIN="$<TARGET_FILE:spray-rigd>")
add_dependencies(replay_round_trip_test spray-rigd)
