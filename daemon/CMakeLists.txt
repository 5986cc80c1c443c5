# The daemon: configuration, real-time loop, supervisor, wiring of control + drivers + sim.
add_subdirectory(dds)

# spray_daemon_core: everything but the run's wiring (daemon_app.cpp) and the field job's
# co-simulation. spray_daemon adds both, with the field job's libraries (maps through GDAL/PROJ,
# the record through SQLite/GEOS): spray-rigd-field and the tests. spray_daemon_lean adds the
# wiring alone: spray-rigd, the vehicle daemon, loads none of those libraries and execs
# spray-rigd-field for --job/--record.
spray_library(spray_daemon_core DIR ${CMAKE_CURRENT_SOURCE_DIR}
  EXCLUDE "/daemon_app[.]cpp$" "/field_cosimulation[.]cpp$"
  PUBLIC_LIBS spray_control spray_sim spray_sim_nodes spray_drivers spray_dds spray_alloc
              spray_field
              tomlplusplus::tomlplusplus
              CLI11::CLI11 nlohmann_json::nlohmann_json
              spdlog::spdlog fmt::fmt Threads::Threads PkgConfig::LIBSYSTEMD
  TEST_LIBS spray_alloc_counter)
add_library(spray_daemon STATIC src/daemon_app.cpp src/field_cosimulation.cpp)
add_library(spray_daemon_lean STATIC src/daemon_app.cpp)
target_link_libraries(spray_daemon PUBLIC spray_daemon_core spray_field_io spray_record)
target_link_libraries(spray_daemon_lean PUBLIC spray_daemon_core)
target_compile_definitions(spray_daemon_lean PRIVATE SPRAY_LEAN_DAEMON)
foreach(t spray_daemon_core spray_daemon spray_daemon_lean)
  spray_warnings(${t})
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_definitions(${t} PRIVATE SPRAY_VERSION="${PROJECT_VERSION}"
    SPRAY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_telemetry.py")
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/spray_rigd_main.cpp)
  add_executable(spray-rigd-field app/spray_rigd_main.cpp)
  target_link_libraries(spray-rigd-field PRIVATE spray_daemon)
  install(TARGETS spray-rigd-field RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/spray-rig)
  add_executable(spray-rigd app/spray_rigd_main.cpp)
  target_link_libraries(spray-rigd PRIVATE spray_daemon_lean)
  # The field job's daemon: in this build tree, else <prefix>/libexec/spray-rig beside <prefix>/sbin.
  file(RELATIVE_PATH rigd_field_rel ${CMAKE_INSTALL_FULL_SBINDIR}
       ${CMAKE_INSTALL_FULL_LIBEXECDIR}/spray-rig/spray-rigd-field)
  target_compile_definitions(spray-rigd PRIVATE SPRAY_LEAN_DAEMON
    SPRAY_RIGD_FIELD_BUILD="$<TARGET_FILE:spray-rigd-field>" SPRAY_RIGD_FIELD_RELATIVE="${rigd_field_rel}")
  install(TARGETS spray-rigd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
  foreach(exe spray-rigd spray-rigd-field)
    spray_warnings(${exe})
    target_link_libraries(${exe} PRIVATE spray_dds spray_alloc_counter)
    # Without --config: the installed default (the source tree's in a build that is not installed
    # is not used, so an installed daemon never reads a developer's checkout).
    target_compile_definitions(${exe} PRIVATE SPRAY_VERSION="${PROJECT_VERSION}"
      SPRAY_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/spray-rig/rig-a.toml")
  endforeach()
endif()
