# spray-dashboard: the rig in a browser. A non-real-time DDS participant (Telemetry and Status in,
# Command out, through the daemon's own Cyclone code) with an HTTP server (Debian's cpp-httplib)
# and one static page drawn with uPlot (npm, from web/package-lock.json, copied beside the page).
# spray_telemetry_tool (its Status JSON) is defined after this directory: a link to a target
# named before it exists is resolved at generate time.
if(NOT TARGET spray_dds)
  message(STATUS "spray-dashboard: skipped (spray_dds not configured; add 'daemon' to SPRAY_COMPONENTS)")
  return()
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

spray_library(spray_dashboard_lib DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_dds spray_telemetry_tool nlohmann_json::nlohmann_json fmt::fmt)

add_executable(spray-dashboard app/spray_dashboard_main.cpp app/dashboard_server.cpp app/field_document.cpp)
spray_warnings(spray-dashboard)
target_include_directories(spray-dashboard PRIVATE app)
target_link_libraries(spray-dashboard PRIVATE spray_dashboard_lib CLI11::CLI11 PkgConfig::CPP_HTTPLIB
                      Threads::Threads)
target_link_libraries(spray-dashboard PRIVATE spray_field_io)  # the field map's --job
# The installed binary serves the installed page, found relative to itself (<prefix>/bin ->
# <prefix>/share/spray-rig/dashboard, so the .deb's /usr and a /usr/local install both work); in
# the build tree it finds web/ beside itself.
include(GNUInstallDirs)
set(SPRAY_DASHBOARD_WEB_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/spray-rig/dashboard)
target_compile_definitions(spray-dashboard PRIVATE
  SPRAY_DASHBOARD_WEB_DIR="${CMAKE_INSTALL_FULL_DATADIR}/spray-rig/dashboard"
  SPRAY_DASHBOARD_WEB_RELATIVE="../${SPRAY_DASHBOARD_WEB_INSTALL_DIR}")
install(TARGETS spray-dashboard RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# --- the page: uPlot from the lock file (npm ci, offline once npm's cache has it) ---------------
find_program(NPM npm)
if(NOT NPM)
  message(FATAL_ERROR "spray-dashboard: npm not found (tools/install-deps.sh installs it)")
endif()
set(web_src ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(web_out ${CMAKE_CURRENT_BINARY_DIR}/web)
set(npm_dir ${CMAKE_CURRENT_BINARY_DIR}/npm)
set(page_files index.html app.js style.css field_map.js)
set(uplot_files uPlot.iife.min.js uPlot.min.css)
set(leaflet_files leaflet.js leaflet.css)  # the field map (vector layers only, no tiles)
set(outputs)
foreach(f ${page_files})
  list(APPEND outputs ${web_out}/${f})
endforeach()
foreach(f ${uplot_files} ${leaflet_files})
  list(APPEND outputs ${web_out}/vendor/${f})
endforeach()
file(MAKE_DIRECTORY ${npm_dir})
list(TRANSFORM page_files PREPEND ${web_src}/ OUTPUT_VARIABLE page_src)
add_custom_command(
  OUTPUT ${outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${npm_dir} ${web_out}/vendor
  COMMAND ${CMAKE_COMMAND} -E copy ${web_src}/package.json ${web_src}/package-lock.json ${npm_dir}/
  COMMAND ${NPM} ci --prefer-offline --no-audit --no-fund --ignore-scripts --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E copy ${npm_dir}/node_modules/uplot/dist/uPlot.iife.min.js
          ${npm_dir}/node_modules/uplot/dist/uPlot.min.css ${web_out}/vendor/
  COMMAND ${CMAKE_COMMAND} -E copy ${npm_dir}/node_modules/leaflet/dist/leaflet.js
          ${npm_dir}/node_modules/leaflet/dist/leaflet.css ${web_out}/vendor/
  COMMAND ${CMAKE_COMMAND} -E copy ${page_src} ${web_out}/
  WORKING_DIRECTORY ${npm_dir}
  DEPENDS ${web_src}/package.json ${web_src}/package-lock.json ${page_src}
  COMMENT "spray-dashboard: npm ci (uPlot, Leaflet) and the page into ${web_out}"
  VERBATIM)
add_custom_target(spray_dashboard_web ALL DEPENDS ${outputs})
add_dependencies(spray-dashboard spray_dashboard_web)
install(DIRECTORY ${web_out}/ DESTINATION ${SPRAY_DASHBOARD_WEB_INSTALL_DIR})
install(FILES ${npm_dir}/node_modules/uplot/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR}
        RENAME uPlot.LICENSE OPTIONAL)
install(FILES ${npm_dir}/node_modules/leaflet/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR}
        RENAME Leaflet.LICENSE OPTIONAL)

# The unit beside spray-rigd's (cmake/SprayPackaging.cmake's directory).
if(SPRAY_SYSTEMD_UNIT_DIR)
  set(dashboard_unit_dir ${SPRAY_SYSTEMD_UNIT_DIR})
else()
  set(dashboard_unit_dir lib/systemd/system)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/systemd/spray-dashboard.service DESTINATION ${dashboard_unit_dir})
