# Pure control math: no CAN, DDS, threads or clocks. fuzzylite is used only at configuration
# time (to precompute the fuzzy surfaces), never in the loop.
spray_library(spray_control DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS PkgConfig::FUZZYLITE
  TEST_LIBS PkgConfig::FUZZYLITE spray_alloc_counter)
