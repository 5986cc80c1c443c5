# spray-tune --can on vcan0 against spray-rig-sim (tune_bus.sh): identification within 5 % of the
# simulated rig's truth, and the safety abort on an over-pressure injected with cangen. On the
# host when its kernel has vcan0, else in the qemu VM of tools/vcan_vm (about 80 s of VM: the
# experiments run in real time, 2 x ~35 s).
if(NOT TARGET spray-tune OR NOT TARGET spray-rig-sim)
  return()
endif()
add_executable(tune_bus_check tune_bus_check.cpp)
spray_warnings(tune_bus_check)
target_link_libraries(tune_bus_check PRIVATE spray_drivers nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt
                      tomlplusplus::tomlplusplus)

include(${PROJECT_SOURCE_DIR}/tools/vcan_vm/SprayVmTest.cmake)
# 250 Hz and allowances for emulated timing in the VM (pressure stale 300 ms, valve heartbeat
# 1000 ms for the tool's safety watch): see tune_bus.sh. The identification is judged only when
# the tool's loop kept time (tune_bus_check.cpp); the abort always.
if(SPRAY_VCAN_WHERE STREQUAL "in_qemu_vm")
  set(_tune_env env TUNE_RATE_HZ=250 TUNE_STALE_MS=300 TUNE_HEARTBEAT_MS=1000)
else()
  set(_tune_env env)
endif()
spray_vm_test(NAME tune_bus
              PAYLOAD_TARGETS spray-tune spray-rig-sim tune_bus_check
              PAYLOAD_FILES ${PROJECT_SOURCE_DIR}/config/rig-a.toml ${PROJECT_SOURCE_DIR}/config/rig-a.dbc
                            ${CMAKE_CURRENT_SOURCE_DIR}/tune_bus.sh
              COMMAND ${_tune_env} sh ./tune_bus.sh
              TIMEOUT 240
              SMP 2
              LABELS tune
              RUN_SERIAL)
