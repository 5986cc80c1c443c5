# spray-rig-sim: the simulated rig of spray-rigd --sim as a process on a SocketCAN interface, the
# other end of the daemon in the hardware-in-the-loop tests (tests/hil). Uses the daemon's config
# loader, so it reads the very file the daemon runs with.
if(NOT TARGET spray_daemon)
  message(STATUS "spray-rig-sim: skipped (needs spray_daemon; add 'daemon' to SPRAY_COMPONENTS)")
  return()
endif()

spray_library(spray_rig_sim DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_daemon_lean  # not the field job's libraries: it runs on the vehicle and in the VM
  TEST_LIBS tomlplusplus::tomlplusplus)

add_executable(spray-rig-sim app/spray_rig_sim_main.cpp)
spray_warnings(spray-rig-sim)
# The counting hooks: the report proves the loop does not allocate.
target_link_libraries(spray-rig-sim PRIVATE spray_rig_sim spray_alloc_counter CLI11::CLI11)
install(TARGETS spray-rig-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
