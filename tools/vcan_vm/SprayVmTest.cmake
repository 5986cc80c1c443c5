# spray_vm_test(): a ctest test that needs a vcan0 (SocketCAN). It runs on the host when the
# host kernel has AF_CAN and vcan0, otherwise inside the qemu VM of tools/vcan_vm. Include this
# file from any tests/<dir>/CMakeLists.txt:
#   include(${PROJECT_SOURCE_DIR}/tools/vcan_vm/SprayVmTest.cmake)
#   spray_vm_test(NAME hil_daemon_rig
#                 PAYLOAD_TARGETS spray-rigd spray-rig-sim
#                 PAYLOAD_FILES ${PROJECT_SOURCE_DIR}/config/rig-a.toml ${CMAKE_CURRENT_SOURCE_DIR}/hil.sh
#                 COMMAND sh ./hil.sh
#                 TIMEOUT 180
#                 SMP 2           # VM CPUs (default 1); ignored on the host
#                 HARNESS uml     # qemu (default) or uml (user-mode-linux); MEM 1024 (MB)
#                 )
# COMMAND runs in the payload dir (/payload in the VM): ./NAME is a copied file or target.
# The first use also adds the fixture test vcan_vm_image (downloads and prepares the kernel
# once per build dir; FIXTURES_SETUP, so its time shows separately).
include_guard(GLOBAL)

# INTERNAL cache: include_guard(GLOBAL) skips this file in every later directory that includes it,
# and a plain variable would exist only in the first one.
set(SPRAY_VCAN_VM_DIR ${CMAKE_CURRENT_LIST_DIR} CACHE INTERNAL "tools/vcan_vm")
set(SPRAY_VCAN_VM_CACHE ${CMAKE_BINARY_DIR}/vcan_vm CACHE PATH
    "Cache for the vcan test VM's kernel and initramfs (reused between runs)")

# Where the vcan tests run is decided once, here, and named in every test: the ctest line then
# says "…in_qemu_vm" on a host without AF_CAN (run-on-vcan.sh makes the same check at run time).
execute_process(COMMAND sh -c "test -e /sys/class/net/vcan0" RESULT_VARIABLE spray_no_host_vcan)
if(spray_no_host_vcan EQUAL 0)
  set(SPRAY_VCAN_WHERE "on_host" CACHE INTERNAL "where the vcan tests run")
else()
  set(SPRAY_VCAN_WHERE "in_qemu_vm" CACHE INTERNAL "where the vcan tests run")
endif()

add_test(NAME vcan_vm_image
         COMMAND bash ${SPRAY_VCAN_VM_DIR}/run-on-vcan.sh --prepare-only --cache ${SPRAY_VCAN_VM_CACHE})
set_tests_properties(vcan_vm_image PROPERTIES FIXTURES_SETUP vcan_vm_image TIMEOUT 600 LABELS "vcan;VM")

function(spray_vm_test)
  cmake_parse_arguments(V "RUN_SERIAL" "NAME;TIMEOUT;SMP;HARNESS;MEM" "PAYLOAD_TARGETS;PAYLOAD_FILES;COMMAND;LABELS"
                        ${ARGN})
  if(NOT V_NAME OR NOT V_COMMAND)
    message(FATAL_ERROR "spray_vm_test: NAME and COMMAND are required")
  endif()
  if(NOT V_TIMEOUT)
    set(V_TIMEOUT 180)
  endif()
  set(file_args)
  foreach(t ${V_PAYLOAD_TARGETS})
    list(APPEND file_args --file $<TARGET_FILE:${t}>)
  endforeach()
  foreach(f ${V_PAYLOAD_FILES})
    list(APPEND file_args --file ${f})
  endforeach()
  math(EXPR vm_timeout "${V_TIMEOUT} - 10")
  if(V_SMP)
    list(APPEND file_args --smp ${V_SMP})
  endif()
  if(V_HARNESS)
    list(APPEND file_args --harness ${V_HARNESS})
  endif()
  if(V_MEM)
    list(APPEND file_args --mem ${V_MEM})
  endif()
  set(test_name ${V_NAME}.${SPRAY_VCAN_WHERE})
  add_test(NAME ${test_name}
           COMMAND bash ${SPRAY_VCAN_VM_DIR}/run-on-vcan.sh --name ${V_NAME}
                   --cache ${SPRAY_VCAN_VM_CACHE} --timeout ${vm_timeout} ${file_args} -- ${V_COMMAND})
  # One vcan user at a time: on a host with vcan0 the tests would share the interface, and in
  # the VM case it keeps two emulated CPUs from competing on a 2-core CI machine.
  set_tests_properties(${test_name} PROPERTIES TIMEOUT ${V_TIMEOUT} FIXTURES_REQUIRED vcan_vm_image
                       RESOURCE_LOCK vcan0 LABELS "vcan;VM;${V_LABELS}")
  if(V_RUN_SERIAL)
    set_tests_properties(${test_name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endfunction()
