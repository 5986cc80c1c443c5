# spray-rigd refuses bad configuration with "file:line:col: key: what" and a non-zero exit.
if(NOT SPRAY_BUILD_TESTS OR NOT TARGET spray-rigd)
  return()
endif()

spray_unit_test(spray_config_errors_test
  SOURCES config_errors_test.cpp
  LIBS fmt::fmt)
target_compile_definitions(spray_config_errors_test PRIVATE
  SPRAY_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SPRAY_RIGD_BIN="$<TARGET_FILE:spray-rigd>")
add_dependencies(spray_config_errors_test spray-rigd)
target_include_directories(spray_config_errors_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
