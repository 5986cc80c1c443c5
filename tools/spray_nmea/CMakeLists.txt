# spray-nmea: NMEA for gpsfake from a job's route (the simulator's NmeaWriter on the true path),
# and the matching speed profile as a spray-rigd scenario, for the field job in real time.
if(NOT TARGET spray_field_io OR NOT TARGET spray_sim)
  return()
endif()
find_package(CLI11 REQUIRED)
add_executable(spray-nmea spray_nmea_main.cpp)
spray_warnings(spray-nmea)
target_link_libraries(spray-nmea PRIVATE spray_sim spray_field_io CLI11::CLI11 fmt::fmt)
