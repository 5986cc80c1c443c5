# The simulated rig as CAN nodes: the plant of spray_sim behind the same DBC codecs the daemon
# uses (transducer, speed ECU, valve motor node, section valve node). Used in-process by
# spray-rigd --sim and as the standalone spray-rig-sim on vcan.
spray_library(spray_sim_nodes DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_sim spray_drivers)
