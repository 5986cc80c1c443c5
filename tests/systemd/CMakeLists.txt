# Offline checks of systemd/ (units and networkd file): systemd-analyze verify must be clean and
# systemd-analyze security --offline exposure must stay <= 2.5.
find_program(SYSTEMD_ANALYZE systemd-analyze)
if(NOT SYSTEMD_ANALYZE)
  message(STATUS "systemd-analyze not found: systemd unit tests skipped")
  return()
endif()

set(SPRAY_MAX_SERVICE_EXPOSURE 2.5 CACHE STRING "Highest acceptable systemd-analyze security exposure")
set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_units.sh)
set(units ${PROJECT_SOURCE_DIR}/systemd)
# verify needs ExecStart's binary: use the built daemon when it is part of this build.
if(TARGET spray-rigd)
  set(daemon_bin $<TARGET_FILE:spray-rigd>)
else()
  set(daemon_bin "")
endif()

foreach(unit spray-rigd.service spray-can@can0.service)
  add_test(NAME systemd.verify.${unit} COMMAND bash ${check} verify ${units} ${unit} ${daemon_bin})
  add_test(NAME systemd.security.${unit}
           COMMAND bash ${check} security ${units} ${unit} ${SPRAY_MAX_SERVICE_EXPOSURE})
endforeach()
# spray-dashboard's unit, with its own binary for verify.
if(TARGET spray-dashboard)
  set(dashboard_bin $<TARGET_FILE:spray-dashboard>)
else()
  set(dashboard_bin "")
endif()
add_test(NAME systemd.verify.spray-dashboard.service
         COMMAND bash ${check} verify ${units} spray-dashboard.service ${dashboard_bin})
add_test(NAME systemd.security.spray-dashboard.service
         COMMAND bash ${check} security ${units} spray-dashboard.service ${SPRAY_MAX_SERVICE_EXPOSURE})
set_tests_properties(systemd.verify.spray-dashboard.service systemd.security.spray-dashboard.service
                     PROPERTIES LABELS systemd TIMEOUT 60)
add_test(NAME systemd.network.80-can COMMAND bash ${check} network ${units} 80-can.network)
set_tests_properties(systemd.verify.spray-rigd.service systemd.verify.spray-can@can0.service
                     systemd.security.spray-rigd.service systemd.security.spray-can@can0.service
                     systemd.network.80-can PROPERTIES LABELS systemd TIMEOUT 60)
