# Two-process DDS tests: a publisher (spray-rigd, or the dds_fake_daemon test double) and
# spray-telemetry as separate processes over loopback. Serialised with RESOURCE_LOCK dds.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray_dds OR NOT TARGET spray-telemetry)
  return()
endif()
find_package(CLI11 REQUIRED)

add_executable(dds_fake_daemon dds_fake_daemon.cpp)
spray_warnings(dds_fake_daemon)
target_link_libraries(dds_fake_daemon PRIVATE spray_dds CLI11::CLI11)

# platform.md: loopback only, unicast discovery (attributes in single quotes: no CMake escaping).
set(SPRAY_DDS_LOOPBACK_URI
  "<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>")
set(script ${CMAKE_CURRENT_SOURCE_DIR}/dds_two_process_test.py)

# spray_dds_test(<name> CHECK <check> DAEMON <command...>)
function(spray_dds_test name)
  cmake_parse_arguments(D "" "CHECK" "DAEMON" ${ARGN})
  add_test(NAME ${name}
           COMMAND /usr/bin/python3 ${script} --check ${D_CHECK}
                   --telemetry $<TARGET_FILE:spray-telemetry> -- ${D_DAEMON}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # The rate check counts arrivals against the configured rate: it also takes the "rt" lock, so
  # no other timing-sensitive or CPU-heavy test (real-time runs, the qemu VM) runs beside it.
  set(locks dds)
  if(D_CHECK STREQUAL "rate")
    list(APPEND locks rt)
  endif()
  set_tests_properties(${name} PROPERTIES RESOURCE_LOCK "${locks}" TIMEOUT 60 LABELS dds
                       ENVIRONMENT "CYCLONEDDS_URI=${SPRAY_DDS_LOOPBACK_URI}")
endfunction()

# The fake daemon (a test double of the bridge) is not checked for the rate: that requirement is
# the real daemon's (dds_spray_rigd_rate below); the fake's publisher runs unscheduled.
foreach(check late accept reject)
  spray_dds_test(dds_fake_daemon_${check} CHECK ${check}
                 DAEMON $<TARGET_FILE:dds_fake_daemon> --duration 8 --commands)
endforeach()

if(TARGET spray-rigd)
  foreach(check rate late accept reject)
    spray_dds_test(dds_spray_rigd_${check} CHECK ${check}
                   DAEMON $<TARGET_FILE:spray-rigd> --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml
                          --sim --time real --duration 8
                          --set dds.enabled=true --set dds.commands_enabled=true)
  endforeach()
  # 64 sections (64 x 1 nozzle; pump and n0 grown with the boom, as tools/bench/scaling.sh).
  string(REPEAT "1," 63 ones)
  spray_dds_test(dds_spray_rigd_sections64 CHECK sections64
                 DAEMON $<TARGET_FILE:spray-rigd> --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml
                        --sim --time real --duration 8
                        --set dds.enabled=true --set dds.commands_enabled=true
                        --set "nozzles.per_section=[${ones}1]"
                        --set sim.rig_a.pump_flow_lpm=213.33 --set sim.rig_a.nominal_nozzles=64
                        --set controller.smc2.pump_flow_lpm=213.33 --set controller.smc2.nominal_nozzles=64)
endif()
