# SocketCAN on a real vcan0: on the host if its kernel has AF_CAN, else in the qemu VM
# (tools/vcan_vm). The output says which ("ran inside qemu VM (host kernel has no AF_CAN)").
if(NOT TARGET socketcan_vcan_test)
  message(STATUS "tests/vcan: socketcan_vcan_test not built (drivers component off): skipping")
  return()
endif()
include(${PROJECT_SOURCE_DIR}/tools/vcan_vm/SprayVmTest.cmake)
spray_vm_test(NAME socketcan_on_vcan
              PAYLOAD_TARGETS socketcan_vcan_test
              COMMAND ./socketcan_vcan_test
              TIMEOUT 180)

# The harness itself must not hide failures: a guest exit code of 7 must come back as 7.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/empty_payload)
add_test(NAME vcan_vm_exit_code
         COMMAND bash -c "\"$0\" --cache \"$1\" \"$2\" -- sh -c 'exit 7'; rc=$?; echo \"guest exit 7 -> run-in-vm.sh exit $rc\"; [ $rc -eq 7 ]"
                 ${PROJECT_SOURCE_DIR}/tools/vcan_vm/run-in-vm.sh ${SPRAY_VCAN_VM_CACHE}
                 ${CMAKE_CURRENT_BINARY_DIR}/empty_payload)
set_tests_properties(vcan_vm_exit_code PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED vcan_vm_image
                     RESOURCE_LOCK vcan0 LABELS "vcan;VM")
