# The record end to end: ISOXML export read back by an independent reader (npm isoxml, from the
# lock file) and the PostGIS farm-database sync against a real cluster.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-record)
  return()
endif()
find_program(NODE node)
find_program(NPM npm)
find_program(OGRINFO ogrinfo)
if(NOT NODE OR NOT NPM OR NOT OGRINFO)
  message(FATAL_ERROR "record tests: node, npm and ogrinfo (gdal-bin) are needed (tools/install-deps.sh)")
endif()

set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
file(MAKE_DIRECTORY ${npm_dir})
add_custom_command(
  OUTPUT ${npm_dir}/node_modules/isoxml/package.json
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${npm_dir}/
  COMMAND ${NPM} ci --prefer-offline --no-audit --no-fund --ignore-scripts --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${npm_dir}/node_modules/isoxml/package.json
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "record tests: npm ci (isoxml, the independent ISOXML reader)"
  VERBATIM)
add_custom_target(spray_record_test_npm ALL DEPENDS ${npm_dir}/node_modules/isoxml/package.json)

add_test(NAME record.isoxml_readback
         COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/isoxml_readback_test.mjs
                 --tool $<TARGET_FILE:spray-record> --job ${PROJECT_SOURCE_DIR}/config/jobs/demo-job.toml
                 --npm-dir ${npm_dir} --out ${CMAKE_CURRENT_BINARY_DIR}/isoxml_out)
set_tests_properties(record.isoxml_readback PROPERTIES LABELS "record" TIMEOUT 180)

if(TARGET spray-sync)
  add_test(NAME record.postgis_sync
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/postgis_sync_test.sh $<TARGET_FILE:spray-record>
                   $<TARGET_FILE:spray-sync> ${PROJECT_SOURCE_DIR}/config/jobs/demo-job.toml)
  set_tests_properties(record.postgis_sync PROPERTIES LABELS "record" TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()
