# The sd_notify / watchdog protocol with the real daemon (the unit test in daemon/test uses a
# fake loop): the script binds NOTIFY_SOCKET itself and runs spray-rigd --sim --time real.
# RESOURCE_LOCK rt: real-time runs are not run side by side.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-rigd)
  return()
endif()
foreach(case stall wrong-pid)
  add_test(NAME notify_watchdog_${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/notify_watchdog_test.py
                   --daemon $<TARGET_FILE:spray-rigd>
                   --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml --case ${case})
  set_tests_properties(notify_watchdog_${case} PROPERTIES TIMEOUT 60 LABELS "notify;systemd"
                       RESOURCE_LOCK rt)
endforeach()
