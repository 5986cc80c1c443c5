# spray-task: the field job in real time beside the daemon. A non-real-time DDS participant (like
# spray-dashboard): GNSS from gpsd, Telemetry and Status from spray-rigd, the field planner, and
# section/rate commands sent that far ahead as the daemon's lead; publishes TaskState.
if(NOT TARGET spray_dds OR NOT TARGET spray_field_io OR NOT TARGET spray_gnss OR NOT TARGET spray_record)
  message(STATUS "spray-task: skipped (needs spray_dds, spray_field_io, spray_gnss and spray_record)")
  return()
endif()
find_package(CLI11 REQUIRED)
# The pure core (task_core) and the DDS side (task_dds) in one library; the core's test links it.
spray_library(spray_task_lib DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_field spray_gnss spray_dds
  TEST_LIBS spray_field)
add_executable(spray-task app/spray_task_main.cpp)
spray_warnings(spray-task)
target_link_libraries(spray-task PRIVATE spray_task_lib spray_field_io spray_record CLI11::CLI11 fmt::fmt)
include(GNUInstallDirs)
install(TARGETS spray-task RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
