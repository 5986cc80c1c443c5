# Cross-check of the C++ DBC codec against python3-canmatrix (an independent implementation):
# random values encoded by one and decoded by the other, both ways, over the rig DBCs and a
# test DBC with Motorola, signed, float, extended and multiplexed signals.
if(NOT TARGET spray_drivers)
  return()
endif()

add_executable(dbc_codec_tool dbc_codec_tool.cpp)
spray_warnings(dbc_codec_tool)
target_link_libraries(dbc_codec_tool PRIVATE spray_drivers)

# Debian's interpreter: the one that sees python3-canmatrix (a pyenv python3 on PATH does not).
set(SPRAY_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's python3-canmatrix")

if(SPRAY_BUILD_TESTS)
  add_test(NAME dbc_canmatrix_cross_check
           COMMAND ${SPRAY_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cross_check.py
                   --tool $<TARGET_FILE:dbc_codec_tool>
                   ${PROJECT_SOURCE_DIR}/config/rig-a.dbc
                   ${PROJECT_SOURCE_DIR}/config/rig-b.dbc
                   ${CMAKE_CURRENT_SOURCE_DIR}/codec_cross_check.dbc)
  set_tests_properties(dbc_canmatrix_cross_check PROPERTIES TIMEOUT 300 LABELS "canmatrix")
endif()
