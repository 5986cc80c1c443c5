# GNSS: fixes from gpsd through libgps (Debian libgps-dev) and a pure validity/quality monitor.
# Knows nothing of control or fields.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps>=3.20)
spray_library(spray_gnss DIR ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE_LIBS PkgConfig::LIBGPS
  TEST_LIBS PkgConfig::LIBGPS)
