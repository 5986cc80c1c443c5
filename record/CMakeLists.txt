# The record: as-applied GeoPackage, the job record (EU 2023/564), ISOXML export/import, farm-database
# sync. No clocks inside the library, and one thread: writer_thread.hpp, the writer that spray-rigd's
# field job and spray-task start (tools/spray_record runs its own, to time it).
find_package(SQLite3 REQUIRED)
find_package(GEOS CONFIG REQUIRED)
find_package(pugixml CONFIG REQUIRED)
pkg_check_modules(PROJ REQUIRED IMPORTED_TARGET proj)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
spray_library(spray_record DIR ${CMAKE_CURRENT_SOURCE_DIR}
  PUBLIC_LIBS spray_control tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
  PRIVATE_LIBS SQLite::SQLite3 GEOS::geos_c pugixml::pugixml PkgConfig::PROJ PkgConfig::LIBPQ fmt::fmt
  TEST_LIBS SQLite::SQLite3)
