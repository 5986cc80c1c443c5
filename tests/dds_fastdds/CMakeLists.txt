# A subscriber from another DDS vendor: Fast DDS 2.9 (Debian's libfastrtps-dev) reading
# spray-rigd's Telemetry and Status through hand-built dynamic types (issue 10, item 5).
if(NOT SPRAY_BUILD_TESTS)
  return()
endif()
find_package(fastrtps 2.9 REQUIRED)  # tools/install-deps.sh installs libfastrtps-dev
find_package(CLI11 REQUIRED)

add_executable(fastdds-spray-subscriber fastdds_subscriber.cpp spray_rig_dynamic_types.cpp)
spray_warnings(fastdds-spray-subscriber)
# No spray library on purpose: this side knows the daemon only through the IDL and the wire.
target_link_libraries(fastdds-spray-subscriber PRIVATE fastrtps CLI11::CLI11
                      nlohmann_json::nlohmann_json)

if(TARGET spray-rigd)
  add_test(NAME dds_fastdds_subscriber
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_interop_test.py
                   --subscriber $<TARGET_FILE:fastdds-spray-subscriber>
                   --profile ${CMAKE_CURRENT_SOURCE_DIR}/fastdds_loopback.xml
                   --daemon $<TARGET_FILE:spray-rigd> --source-dir ${PROJECT_SOURCE_DIR})
  # "rt": it runs the real-time daemon and counts arrivals, like dds_spray_rigd_rate.
  set_tests_properties(dds_fastdds_subscriber PROPERTIES LABELS dds RESOURCE_LOCK "dds;rt"
                       TIMEOUT 90)
endif()
