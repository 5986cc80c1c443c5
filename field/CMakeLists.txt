# The field job's pure library: local frame geometry, boom footprint, coverage map, field map
# (boundary and prescription lookup) and the section and rate planner. No DDS, threads or clocks.
spray_library(spray_field DIR ${CMAKE_CURRENT_SOURCE_DIR}
)
# Maps through GDAL/OGR and PROJ, and the job file (toml++).
add_subdirectory(io)
# The planner's cost per fix and its memory against the field's size (PERFORMANCE.md).
add_executable(spray-field-cost bench/field_planner_cost.cpp)
spray_warnings(spray-field-cost)
target_link_libraries(spray-field-cost PRIVATE spray_field)
