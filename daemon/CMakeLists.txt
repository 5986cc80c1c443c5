# The daemon: configuration, real-time loop, supervisor, wiring of control + drivers + sim.
add_subdirectory(dds)

spray_library(spray_daemon DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_control spray_sim spray_sim_nodes spray_drivers spray_dds spray_alloc
              spray_field_io spray_record
              tomlplusplus::tomlplusplus
              CLI11::CLI11 nlohmann_json::nlohmann_json
              spdlog::spdlog fmt::fmt Threads::Threads PkgConfig::LIBSYSTEMD
  TEST_LIBS spray_alloc_counter)

target_compile_definitions(spray_daemon PRIVATE SPRAY_VERSION="${PROJECT_VERSION}"
  SPRAY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_telemetry.py")

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/spray_rigd_main.cpp)
  add_executable(spray-rigd app/spray_rigd_main.cpp)
  spray_warnings(spray-rigd)
  target_link_libraries(spray-rigd PRIVATE spray_daemon)
  if(TARGET spray_dds)
    target_link_libraries(spray-rigd PRIVATE spray_dds)
  endif()
  install(TARGETS spray-rigd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
endif()
if(TARGET spray-rigd)
  target_link_libraries(spray-rigd PRIVATE spray_alloc_counter)
  # Without --config: the installed default (the source tree's in a build that is not installed
  # is not used, so an installed daemon never reads a developer's checkout).
  target_compile_definitions(spray-rigd PRIVATE SPRAY_VERSION="${PROJECT_VERSION}"
    SPRAY_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/spray-rig/rig-a.toml")
endif()
