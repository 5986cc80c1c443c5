# spray-dashboard end to end: spray-rigd --sim --time real with DDS on loopback, the dashboard,
# and (browser test) Debian's chromium driven headless by playwright-core from package-lock.json.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-dashboard OR NOT TARGET spray-rigd)
  return()
endif()
find_program(NODE node)
find_program(NPM npm)
find_program(CURL curl)
if(NOT NODE OR NOT NPM OR NOT CURL)
  message(FATAL_ERROR "dashboard tests: node, npm and curl are needed (tools/install-deps.sh)")
endif()

set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
file(MAKE_DIRECTORY ${npm_dir})
add_custom_command(
  OUTPUT ${npm_dir}/node_modules/playwright-core/package.json
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}/
  COMMAND ${NPM} ci --prefer-offline --no-audit --no-fund --ignore-scripts --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${npm_dir}/node_modules/playwright-core/package.json
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "dashboard tests: npm ci (playwright-core; the browser is Debian's chromium)"
  VERBATIM)
add_custom_target(spray_dashboard_test_npm ALL DEPENDS ${npm_dir}/node_modules/playwright-core/package.json)

# platform.md: loopback only, unicast discovery (the same URI as tests/dds).
set(loopback_uri
  "<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>")
set(common --daemon $<TARGET_FILE:spray-rigd> --dashboard $<TARGET_FILE:spray-dashboard>
           --config ${PROJECT_SOURCE_DIR}/config/rig-a.toml
           --scenario ${PROJECT_SOURCE_DIR}/config/scenarios/field-pass.toml)

# The field map check needs spray-task, spray-nmea and gpsfake.
set(field_map)
find_program(GPSFAKE_FOR_MAP gpsfake)
if(TARGET spray-task AND TARGET spray-nmea AND GPSFAKE_FOR_MAP)
  set(field_map --task $<TARGET_FILE:spray-task> --nmea $<TARGET_FILE:spray-nmea>
                --job ${PROJECT_SOURCE_DIR}/tests/field_live/fixtures/job.toml)
endif()
add_test(NAME dashboard.browser
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_browser_test.mjs ${common}
                 --npm-dir ${npm_dir} --out ${CMAKE_CURRENT_BINARY_DIR}/out ${field_map})
add_test(NAME dashboard.http
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_http_test.sh ${common})
# Each picks its own DDS domain and port; the browser is CPU-heavy, so the timing-sensitive
# tests (lock "rt") do not run beside either.
set_tests_properties(dashboard.browser dashboard.http PROPERTIES
  LABELS "dashboard;dds" TIMEOUT 180 RESOURCE_LOCK rt
  ENVIRONMENT "CYCLONEDDS_URI=${loopback_uri}")
