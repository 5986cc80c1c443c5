# spray-telemetry: operator-side DDS tool (live view, CSV recorder, status query, commands).
if(NOT TARGET spray_dds)
  message(STATUS "spray-telemetry: skipped (spray_dds not configured; add 'daemon' to SPRAY_COMPONENTS)")
  return()
endif()
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

spray_library(spray_telemetry_tool DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_dds nlohmann_json::nlohmann_json fmt::fmt)

add_executable(spray-telemetry app/spray_telemetry_main.cpp)
spray_warnings(spray-telemetry)
target_link_libraries(spray-telemetry PRIVATE spray_telemetry_tool CLI11::CLI11)
install(TARGETS spray-telemetry RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
