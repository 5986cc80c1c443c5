# Fuzzing harnesses, one per input surface (docs/design.md, "Fuzzing"). Each is an
# LLVMFuzzerTestOneInput that builds two ways:
#  - by default (any compiler) it links replay_main.cpp and ctest runs it on its seed corpus
#    (label "fuzz"): every input that ever found a bug stays a regression test;
#  - with -DSPRAY_FUZZ=ON under clang it links libFuzzer (-fsanitize=fuzzer) for tools/fuzz.sh;
#    the whole tree then wants -DSPRAY_SANITIZE=fuzzer-no-link,address,undefined for coverage.
option(SPRAY_FUZZ "Link the fuzz harnesses with libFuzzer (clang only)" OFF)

set(_spray_libfuzzer OFF)
if(SPRAY_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(_spray_libfuzzer ON)
  else()
    message(WARNING "SPRAY_FUZZ needs clang (libFuzzer); ${CMAKE_CXX_COMPILER_ID} builds the "
                    "harnesses with replay_main.cpp instead")
  endif()
endif()

if(NOT TARGET spray_daemon OR NOT TARGET spray_dds)
  return()  # a partial SPRAY_COMPONENTS build: the harnesses need every library
endif()

set(_fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
if(NOT _spray_libfuzzer)
  add_library(spray_fuzz_replay_main OBJECT replay_main.cpp)
  spray_warnings(spray_fuzz_replay_main)
endif()

# spray_fuzz_target(<short name> LIBS ...): fuzz_<name>.cpp -> executable fuzz_<name>, its seed
# corpus corpus/<name>/ and the ctest fuzz_corpus.<name>.
function(spray_fuzz_target name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  set(target fuzz_${name})
  add_executable(${target} ${_fuzz_dir}/fuzz_${name}.cpp)
  spray_warnings(${target})
  target_include_directories(${target} PRIVATE ${_fuzz_dir})
  target_compile_definitions(${target} PRIVATE SPRAY_FUZZ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${target} PRIVATE ${F_LIBS})
  if(_spray_libfuzzer)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    # -runs=0: execute the corpus once, no mutation; a crash artifact goes to the build tree,
    # not to the working directory (the source tree).
    set(args -runs=0 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${target}- ${_fuzz_dir}/corpus/${name})
  else()
    target_link_libraries(${target} PRIVATE spray_fuzz_replay_main)
    set(args ${_fuzz_dir}/corpus/${name})
  endif()
  if(SPRAY_BUILD_TESTS)
    add_test(NAME fuzz_corpus.${name} COMMAND ${target} ${args}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(fuzz_corpus.${name} PROPERTIES LABELS fuzz TIMEOUT 300
                         ENVIRONMENT "SPRAY_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endif()
endfunction()

spray_fuzz_target(dbc_parser LIBS spray_drivers)
spray_fuzz_target(candump_log LIBS spray_drivers)
spray_fuzz_target(can_devices LIBS spray_daemon)
spray_fuzz_target(rig_config LIBS spray_daemon spray_dds)
spray_fuzz_target(scenario_toml LIBS spray_sim tomlplusplus::tomlplusplus)
spray_fuzz_target(command_validator LIBS spray_daemon spray_dds)
