# Field maps through GDAL/OGR (drivers, and PROJ through OGR's spatial references), GEOS for the
# validity reason, and the job file (toml++). Used by spray-task and spray-rigd --sim --job.
find_package(GDAL CONFIG REQUIRED)
find_package(GEOS CONFIG REQUIRED)
spray_library(spray_field_io DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_field spray_control
  PRIVATE_LIBS GDAL::GDAL GEOS::geos_c tomlplusplus::tomlplusplus
  TEST_LIBS GDAL::GDAL)
