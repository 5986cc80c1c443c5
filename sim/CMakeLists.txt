# Simulated rigs (plant models of the papers), vehicle and scenarios, and the benchmark metrics.
# Pure: no CAN, DDS or threads; shared by spray-rigd --sim, spray-rig-sim and the tests.
# toml++ is private (only scenario_toml.cpp parses); a test that includes scenario_toml.hpp
# needs it too, hence TEST_LIBS.
spray_library(spray_sim DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_control
  PRIVATE_LIBS tomlplusplus::tomlplusplus
  TEST_LIBS tomlplusplus::tomlplusplus spray_alloc_counter)
add_subdirectory(can_nodes)
