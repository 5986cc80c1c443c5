# Install rules for the systemd integration and the CPack .deb (package "spray-rigd").
# Included from the top-level CMakeLists.txt after all install() rules. Build the package with:
#   cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
#   cmake --build build -j2 && (cd build && cpack -G DEB)     # -> build/spray-rigd_<ver>_<arch>.deb
# The package installs under /usr and /etc whatever CMAKE_INSTALL_PREFIX is (it stays /usr/local
# for `cmake --install`): every install() destination is relative to the prefix, or resolved at
# install time (the configs, top-level CMakeLists.txt), and CPack installs with prefix /usr.
# (The normal test run does not build the package.)

set(SPRAY_SYSTEMD_DIR ${PROJECT_SOURCE_DIR}/systemd)
# Relative to the prefix: /usr/lib/systemd/{system,network} with prefix /usr (systemd's vendor
# dirs on merged-/usr Debian), /usr/local/lib/systemd/... for a local install (also searched).
set(SPRAY_SYSTEMD_UNIT_DIR lib/systemd/system CACHE STRING "Where systemd units are installed")
set(SPRAY_SYSTEMD_NETWORK_DIR lib/systemd/network CACHE STRING "Where networkd files are installed")

install(FILES ${SPRAY_SYSTEMD_DIR}/spray-rigd.service ${SPRAY_SYSTEMD_DIR}/spray-can@.service
        DESTINATION ${SPRAY_SYSTEMD_UNIT_DIR} COMPONENT runtime)
install(FILES ${SPRAY_SYSTEMD_DIR}/80-can.network
        DESTINATION ${SPRAY_SYSTEMD_NETWORK_DIR} COMPONENT runtime)
install(FILES ${SPRAY_SYSTEMD_DIR}/README.md RENAME systemd.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
# The unit uses DynamicUser= and State/Logs/RuntimeDirectory=; the one static object is the group
# spray-rt that may write /dev/cpu_dma_latency (PM QoS), with the udev rule that grants it.
set(SPRAY_SYSUSERS_DIR lib/sysusers.d CACHE STRING "Where sysusers.d files are installed")
set(SPRAY_UDEV_RULES_DIR lib/udev/rules.d CACHE STRING "Where udev rules are installed")
install(FILES ${SPRAY_SYSTEMD_DIR}/sysusers.d/spray-rig.conf
        DESTINATION ${SPRAY_SYSUSERS_DIR} COMPONENT runtime)
install(FILES ${SPRAY_SYSTEMD_DIR}/60-spray-cpu-dma-latency.rules
        DESTINATION ${SPRAY_UDEV_RULES_DIR} COMPONENT runtime)

# --- CPack: one binary .deb -------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME spray-rigd)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "spray-rig project")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_CONTACT "spray-rig maintainers <spray-rig@example.org>")
# A Debian package lives under /usr (and /etc), whatever prefix `cmake --install` would use.
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # spray-rigd_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CPACK_PACKAGE_CONTACT}" CACHE STRING "Debian Maintainer field")
set(CPACK_DEBIAN_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "Closed-loop boom pressure (and so L/ha dose) control over SocketCAN, with DDS\ntelemetry, systemd watchdog integration and a hardened service unit.")
# Runtime libraries. dpkg-shlibdeps (dpkg-dev) derives them, with version bounds, from what the
# binary really links; without it, the Debian 12 names (checked with apt-cache / dpkg -S).
find_program(SPRAY_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(SPRAY_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "libspdlog1.10, libfmt9, libfuzzylite6.0, libddsc0debian, libsystemd0, libstdc++6, libc6")
endif()
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, iproute2")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils, cyclonedds-tools")
# /etc files must be listed as conffiles so dpkg keeps local edits; the list is generated from
# what is actually staged under etc/ (CPack does not do this itself).
set(SPRAY_DEB_CONTROL_DIR ${PROJECT_BINARY_DIR}/debian-control)
file(MAKE_DIRECTORY ${SPRAY_DEB_CONTROL_DIR})
foreach(script postinst prerm postrm)
  file(COPY ${SPRAY_SYSTEMD_DIR}/debian/${script} DESTINATION ${SPRAY_DEB_CONTROL_DIR}
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
endforeach()
file(WRITE ${SPRAY_DEB_CONTROL_DIR}/conffiles "")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${SPRAY_DEB_CONTROL_DIR}/conffiles;${SPRAY_DEB_CONTROL_DIR}/postinst;${SPRAY_DEB_CONTROL_DIR}/prerm;${SPRAY_DEB_CONTROL_DIR}/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(SPRAY_DEB_CONFFILES ${SPRAY_DEB_CONTROL_DIR}/conffiles)
configure_file(${CMAKE_CURRENT_LIST_DIR}/SprayDebConffiles.cmake.in
               ${PROJECT_BINARY_DIR}/SprayDebConffiles.cmake @ONLY)
set(CPACK_PRE_BUILD_SCRIPTS ${PROJECT_BINARY_DIR}/SprayDebConffiles.cmake)

include(CPack)
