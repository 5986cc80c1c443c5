# spray-tune: identifies a rig (dead zone, delays, reaction curves) through the daemon's own CAN
# path and writes a tuned controller config. Library spray_tune (experiments, pure analysis,
# output) with its tests beside it; the executable from app/.
if(NOT TARGET spray_daemon)
  message(STATUS "spray-tune: skipped (needs spray_daemon; add 'daemon' to SPRAY_COMPONENTS)")
  return()
endif()

spray_library(spray_tune DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_daemon_lean  # not the field job's libraries: it runs on the vehicle and in the VM
  TEST_LIBS tomlplusplus::tomlplusplus)

add_executable(spray-tune app/spray_tune_main.cpp)
spray_warnings(spray-tune)
target_link_libraries(spray-tune PRIVATE spray_tune CLI11::CLI11)
install(TARGETS spray-tune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Label every discovered test "tune" (ctest -L tune). gtest_discover_tests fills <target>_TESTS
# when ctest reads the directory; this file is read after those, so it can name them.
if(SPRAY_BUILD_TESTS)
  file(GLOB _tune_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_test.cpp)
  set(_label_file ${CMAKE_CURRENT_BINARY_DIR}/spray_tune_labels.cmake)
  set(_content "")
  foreach(t ${_tune_tests})
    get_filename_component(tname ${t} NAME_WE)
    string(APPEND _content "if(DEFINED spray_tune_${tname}_TESTS)\n"
                           "  set_tests_properties(\${spray_tune_${tname}_TESTS} PROPERTIES LABELS tune)\n"
                           "endif()\n")
    if(TARGET spray_tune_${tname})
      target_compile_definitions(spray_tune_${tname} PRIVATE SPRAY_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endif()
  endforeach()
  file(GENERATE OUTPUT ${_label_file} CONTENT "${_content}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_label_file})
endif()
