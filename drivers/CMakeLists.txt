# CAN: bus interface (SocketCAN, in-process virtual bus), DBC codec, candump logs, the rig's
# device codecs. Knows nothing of control laws.
spray_library(spray_drivers DIR ${CMAKE_CURRENT_SOURCE_DIR} TEST_LIBS spray_alloc_counter)

# SocketCAN tests that need a real vcan0: built here, not globbed into the host ctest run;
# tests/vcan runs the binary on a host with vcan0 or inside the qemu VM (tools/vcan_vm).
if(SPRAY_BUILD_TESTS AND TARGET spray_drivers)
  add_executable(socketcan_vcan_test ${CMAKE_CURRENT_SOURCE_DIR}/vcan_test/socketcan_vcan_test.cpp)
  spray_warnings(socketcan_vcan_test)
  target_link_libraries(socketcan_vcan_test PRIVATE spray_drivers spray_alloc_counter GTest::gtest GTest::gtest_main)
endif()
if(TARGET spray_drivers)
  get_target_property(_spray_drivers_type spray_drivers TYPE)
  if(NOT _spray_drivers_type STREQUAL "INTERFACE_LIBRARY")
    target_link_libraries(spray_drivers PUBLIC Threads::Threads)  # LogRecorder's writer thread
  endif()
endif()
# GNSS from gpsd (libgps): its own library so that only its users link libgps.
add_subdirectory(gnss)
