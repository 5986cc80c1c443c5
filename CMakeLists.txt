cmake_minimum_required(VERSION 3.25)
project(spray-rig VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Real-time boom-pressure and dose-rate control daemon for agricultural sprayers")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(SPRAY_WERROR "Treat warnings as errors (on in CI)" OFF)
option(SPRAY_BUILD_TESTS "Build the test suite" ON)
# e.g. -DSPRAY_SANITIZE=address,undefined (tools/sanitize.sh): every target, tests included.
set(SPRAY_SANITIZE "" CACHE STRING "Sanitizers for -fsanitize= (empty: none)")
if(SPRAY_SANITIZE)
  add_compile_options(-fsanitize=${SPRAY_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SPRAY_SANITIZE})
endif()
# Components to configure; lets one part be built while another is being written.
set(SPRAY_COMPONENTS "control;sim;drivers;daemon;tools;tests" CACHE STRING "Subdirectories to build")

include(GNUInstallDirs)
include(cmake/SprayWarnings.cmake)
include(cmake/SprayLibrary.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(Threads REQUIRED)

if(SPRAY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# spray_unit_test(<name> SOURCES ... LIBS ...): a gtest binary registered with ctest.
function(spray_unit_test name)
  if(NOT SPRAY_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  spray_warnings(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES ENVIRONMENT "SPRAY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# The allocation counter is a leaf every component's tests may use (daemon/alloc/CMakeLists.txt).
add_subdirectory(daemon/alloc)
# field/ (the field job's library) is built with the daemon, which uses it, even where an
# existing cache's SPRAY_COMPONENTS predates it.
foreach(component control sim field drivers daemon tools tests)
  if((component IN_LIST SPRAY_COMPONENTS OR (component STREQUAL "field" AND "daemon" IN_LIST SPRAY_COMPONENTS))
     AND EXISTS ${PROJECT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()

install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/spray-rig
        FILES_MATCHING PATTERN "*.toml" PATTERN "*.dbc")
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
include(cmake/SprayPackaging.cmake)
