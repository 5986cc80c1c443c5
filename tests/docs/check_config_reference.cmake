# Fails when docs/configuration.md is not what the daemon generates from its key reads now.
execute_process(COMMAND ${DAEMON} --print-config-reference ${CONFIG_DIR}
                OUTPUT_VARIABLE generated ERROR_VARIABLE warnings RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "spray-rigd --print-config-reference failed (${rc}): ${warnings}")
endif()
if(NOT EXISTS ${PAGE})
  message(FATAL_ERROR "${PAGE} is missing: generate it with `cmake --build build --target config-reference`")
endif()
file(READ ${PAGE} committed)
if(NOT committed STREQUAL generated)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/configuration.generated.md "${generated}")
  message(FATAL_ERROR
    "docs/configuration.md is stale: the code's keys (type, default, range, meaning) changed.\n"
    "Regenerate it with `cmake --build build --target config-reference` and commit it.\n"
    "What the code generates now: ${CMAKE_CURRENT_BINARY_DIR}/configuration.generated.md")
endif()
if(warnings)
  message(FATAL_ERROR "keys without a meaning (add them to daemon/src/config_key_meanings.cpp):\n${warnings}")
endif()
message(STATUS "docs/configuration.md matches the code")
