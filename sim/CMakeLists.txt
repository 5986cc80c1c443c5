# Simulated rigs (plant models of the papers), vehicle and scenarios, and the benchmark metrics.
# Pure: no CAN, DDS or threads; shared by spray-rigd --sim, spray-rig-sim and the tests.
spray_library(spray_sim DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_control)
