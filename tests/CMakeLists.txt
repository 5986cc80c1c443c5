# Cross-cutting tests (end to end, HIL on vcan in a VM, DDS, systemd); unit tests live beside
# their units. Each subdirectory registers its own tests.
# spray_closed_loop_test(<name> SOURCES ...): a gtest that runs the daemon in-process on the
# simulated rig (tests/support/closed_loop_run.hpp), with the source tree at hand.
function(spray_closed_loop_test name)
  cmake_parse_arguments(C "" "" "SOURCES" ${ARGN})
  spray_unit_test(${name} SOURCES ${C_SOURCES} LIBS spray_daemon spray_alloc_counter)
  if(TARGET ${name})
    target_compile_definitions(${name} PRIVATE SPRAY_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  endif()
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(d ${test_dirs})
  if(IS_DIRECTORY ${d} AND EXISTS ${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
