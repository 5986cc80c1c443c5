# The field job in real time: spray-rigd --sim --time real, spray-task, gpsd fed by gpsfake with
# the NMEA spray-nmea writes along the job's route; ~100 s of wall time each.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-task OR NOT TARGET spray-rigd OR NOT TARGET spray-nmea)
  return()
endif()
set(loopback_uri
  "<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>")
add_test(NAME field_live.realtime
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/field_live_test.sh
                 --daemon $<TARGET_FILE:spray-rigd> --task $<TARGET_FILE:spray-task>
                 --nmea $<TARGET_FILE:spray-nmea> --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml
                 --job ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/job.toml --expect-rate 110
                 --out ${CMAKE_CURRENT_BINARY_DIR}/out)
# The demo field (8 sections, 24 m): 95 s of its lead-in and headland round in real time; the fix
# is lost 40 s in, and RTK fixed at 20 cm (eph above the warning) 65 s in (the job requires RTK).
add_test(NAME field_live.demo
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/field_live_test.sh
                 --daemon $<TARGET_FILE:spray-rigd> --task $<TARGET_FILE:spray-task>
                 --nmea $<TARGET_FILE:spray-nmea> --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml
                 --job ${PROJECT_SOURCE_DIR}/config/fields/demo/job.toml --lose 40:3
                 --degrade 65:3:rtk_fixed:0.2 --duration 95 --min-switches 1
                 --out ${CMAKE_CURRENT_BINARY_DIR}/out-demo)
set_tests_properties(field_live.realtime field_live.demo PROPERTIES LABELS "field;dds;gnss" TIMEOUT 240
                     RESOURCE_LOCK rt ENVIRONMENT "CYCLONEDDS_URI=${loopback_uri}")
