# The daemon: configuration, real-time loop, supervisor, wiring of control + drivers + sim.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dds/CMakeLists.txt)
  add_subdirectory(dds)
endif()

spray_library(spray_daemon DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_control spray_sim spray_drivers tomlplusplus::tomlplusplus
              spdlog::spdlog fmt::fmt Threads::Threads PkgConfig::LIBSYSTEMD)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/spray_rigd_main.cpp)
  add_executable(spray-rigd app/spray_rigd_main.cpp)
  spray_warnings(spray-rigd)
  target_link_libraries(spray-rigd PRIVATE spray_daemon)
  if(TARGET spray_dds)
    target_link_libraries(spray-rigd PRIVATE spray_dds)
  endif()
  install(TARGETS spray-rigd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
endif()
