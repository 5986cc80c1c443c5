# The documentation against the code: the generated configuration reference must be the one
# committed, every key must have a meaning, and the README must link every docs/ page.
if(NOT TARGET spray-rigd)
  return()
endif()
set(reference_page ${PROJECT_SOURCE_DIR}/docs/configuration.md)
# One command regenerates the page: cmake --build build --target config-reference
add_custom_target(config-reference
  COMMAND $<TARGET_FILE:spray-rigd> --print-config-reference ${PROJECT_SOURCE_DIR}/config
          > ${reference_page}
  DEPENDS spray-rigd
  COMMENT "Writing docs/configuration.md from the code's key reads"
  VERBATIM)
add_test(NAME config_reference.up_to_date
  COMMAND ${CMAKE_COMMAND} -DDAEMON=$<TARGET_FILE:spray-rigd> -DCONFIG_DIR=${PROJECT_SOURCE_DIR}/config
          -DPAGE=${reference_page} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_config_reference.cmake)
add_test(NAME docs.readme_links_every_page
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_links.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(config_reference.up_to_date docs.readme_links_every_page
                     PROPERTIES LABELS docs TIMEOUT 60)
