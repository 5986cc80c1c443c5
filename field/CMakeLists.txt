# The field job's pure library: local frame geometry, boom footprint, coverage map, field map
# (boundary and prescription lookup) and the section and rate planner. No DDS, threads or clocks.
spray_library(spray_field DIR ${CMAKE_CURRENT_SOURCE_DIR}
)
# Maps through GDAL/OGR and PROJ, and the job file (toml++).
add_subdirectory(io)
