# GNSS end to end: a real gpsd fed by gpsfake (Debian gpsd, gpsd-clients) on loopback, replaying
# NMEA that the simulator's writer produced; the driver and its monitor must see every phase.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_gnss OR NOT TARGET spray_sim)
  return()
endif()
find_program(GPSFAKE gpsfake)
find_program(GPSD gpsd PATHS /usr/sbin /sbin)
if(NOT GPSFAKE OR NOT GPSD)
  message(FATAL_ERROR "gnss tests: gpsfake and gpsd are needed (tools/install-deps.sh)")
endif()
spray_unit_test(gnss_gpsfake_test SOURCES gpsfake_test.cpp LIBS spray_gnss spray_sim)
target_compile_definitions(gnss_gpsfake_test PRIVATE SPRAY_GPSFAKE="${GPSFAKE}"
                           SPRAY_GPSD_DIR="$<PATH:GET_PARENT_PATH,${GPSD}>")
