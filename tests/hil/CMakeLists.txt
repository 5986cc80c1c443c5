# Hardware-in-the-loop on vcan0: spray-rigd against spray-rig-sim as two processes (hil.sh), on
# the host when its kernel has AF_CAN and vcan0, else in the qemu VM of tools/vcan_vm.
if(NOT TARGET spray-rigd OR NOT TARGET spray-rig-sim)
  message(STATUS "tests/hil: spray-rigd or spray-rig-sim not built: skipping")
  return()
endif()

add_executable(hil_check hil_check.cpp)
spray_warnings(hil_check)
target_link_libraries(hil_check PRIVATE spray_drivers nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt)

include(${PROJECT_SOURCE_DIR}/tools/vcan_vm/SprayVmTest.cmake)
set(hil_files ${PROJECT_SOURCE_DIR}/config/rig-a.toml ${PROJECT_SOURCE_DIR}/config/rig-a.dbc
              ${CMAKE_CURRENT_SOURCE_DIR}/hil.sh ${CMAKE_CURRENT_SOURCE_DIR}/field-pass-short.toml)
# The field pass shortened to 12 s (the VM runs in real time and CI has ~30 s for it), both loops
# at 250 Hz (in-process the figures are those of 1 kHz: dose error +1.70 % vs +1.72 %), 2 emulated
# CPUs: at 1 kHz on one the two loops starve each other. hil_check judges the dose error only when
# the loops kept time (tools/vcan_vm/README.md, "HIL").
spray_vm_test(NAME hil_daemon_rig_on_vcan
              PAYLOAD_TARGETS spray-rigd spray-rig-sim hil_check
              PAYLOAD_FILES ${hil_files}
              COMMAND env HIL_RATE_HZ=250 sh ./hil.sh ./field-pass-short.toml 12
              TIMEOUT 120
              SMP 2
              RUN_SERIAL)  # the VM keeps time only when nothing else runs

# The whole 40 s field pass (about 50 s of VM): off in CI, -DSPRAY_HIL_FULL_FIELD_PASS=ON.
option(SPRAY_HIL_FULL_FIELD_PASS "Also run the 40 s field pass as a HIL test on vcan" OFF)
if(SPRAY_HIL_FULL_FIELD_PASS)
  spray_vm_test(NAME hil_field_pass_full_on_vcan
                PAYLOAD_TARGETS spray-rigd spray-rig-sim hil_check
                PAYLOAD_FILES ${hil_files} ${PROJECT_SOURCE_DIR}/config/scenarios/field-pass.toml
                COMMAND env HIL_RATE_HZ=250 sh ./hil.sh ./field-pass.toml 40
                TIMEOUT 180
                SMP 2
                RUN_SERIAL)
endif()

# The fault table on the bus (hil_faults.sh, docs/results.md, "The fault table on a bus"): every row of the
# supervisor's table injected from outside the daemon, SIGKILL + restart and SIGTERM; DDS on.
add_executable(hil_faults_check hil_faults_check.cpp)
spray_warnings(hil_faults_check)
target_link_libraries(hil_faults_check PRIVATE spray_drivers nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt)
# Run through run-hil-faults.sh, which keeps the table the guest prints (out/hil-faults.{json,md},
# for PERFORMANCE.md), in the qemu VM at 250 Hz: about 70 s of VM, run alone (RUN_SERIAL). On a
# quiet 2-core machine every row passes (two runs of 2026-12-22, 17 of 17); on one that other VMs
# and builds load, the emulated guest stalls and rows fail (tools/vcan_vm/README.md, "HIL fault
# suite"). -DSPRAY_HIL_FAULTS=OFF leaves it out; by hand: bash tests/hil/run-hil-faults.sh
set(hil_faults_files ${PROJECT_SOURCE_DIR}/config/rig-a.toml ${PROJECT_SOURCE_DIR}/config/rig-a.dbc
    ${CMAKE_CURRENT_SOURCE_DIR}/hil_faults.sh ${CMAKE_CURRENT_SOURCE_DIR}/faults.toml
    ${CMAKE_CURRENT_SOURCE_DIR}/resume.toml)
option(SPRAY_HIL_FAULTS "Add the HIL fault suite on vcan (hil_faults_on_vcan, ~70 s of VM)" ON)
if(TARGET spray-telemetry AND SPRAY_HIL_FAULTS)
  set(hil_faults_args)
  foreach(t spray-rigd spray-rig-sim spray-telemetry hil_faults_check)
    list(APPEND hil_faults_args --file $<TARGET_FILE:${t}>)
  endforeach()
  find_program(SPRAY_CHRT chrt)  # util-linux: the injector's priority in the guest (hil_faults.sh)
  if(SPRAY_CHRT)
    list(APPEND hil_faults_files ${SPRAY_CHRT})
  endif()
  foreach(f ${hil_faults_files})
    list(APPEND hil_faults_args --file ${f})
  endforeach()
  add_test(NAME hil_faults_on_vcan.${SPRAY_VCAN_WHERE}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-hil-faults.sh
                   --out ${PROJECT_SOURCE_DIR}/out --cache ${SPRAY_VCAN_VM_CACHE} ${hil_faults_args})
  set_tests_properties(hil_faults_on_vcan.${SPRAY_VCAN_WHERE} PROPERTIES TIMEOUT 240
                       FIXTURES_REQUIRED vcan_vm_image RESOURCE_LOCK vcan0 RUN_SERIAL TRUE
                       LABELS "vcan;VM;hil_full")
endif()
