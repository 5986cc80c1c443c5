#!/usr/bin/env bash
# Installs every Debian package the build, the tests and the tools need (Debian 12).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
packages=(
  cmake ninja-build g++ pkg-config git clang libclang-rt-14-dev
  libeigen3-dev libspdlog-dev libfmt-dev libtomlplusplus-dev libcli11-dev
  libreaderwriterqueue-dev libsystemd-dev libfuzzylite-dev nlohmann-json3-dev
  cyclonedds-dev cyclonedds-tools libfastrtps-dev libfastcdr-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  can-utils rt-tests iproute2 systemd
  python3 python3-matplotlib python3-numpy python3-canmatrix
  qemu-system-x86 busybox-static xz-utils zstd cpio
  libcpp-httplib-dev chromium curl
  # the field job (maps: GDAL/OGR, PROJ, GEOS) and the record (GeoPackage, ISOXML, PostGIS sync)
  libgdal-dev gdal-bin libproj-dev libgeos-dev libsqlite3-dev libpugixml-dev libpq-dev
  postgresql postgresql-15-postgis-3
  gpsd gpsd-clients libgps-dev                   # GNSS from gpsd, gpsfake tests
)
# spray-dashboard's page (uPlot) and its browser test (playwright-core) come from npm lock files;
# Debian's npm only where the machine has no Node.js/npm of its own.
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#packages[@]} packages present"
fi
