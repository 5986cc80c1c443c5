#!/usr/bin/env bash
# The test suite again under AddressSanitizer + UndefinedBehaviorSanitizer (CI runs it after
# tools/test-all.sh). Every target is built with -fsanitize (SPRAY_SANITIZE); a finding aborts
# its test (-fno-sanitize-recover). Not run here: the qemu VM tests (the VM image has no libasan)
# and the canmatrix cross-check (1 M values through Python, no sanitizer signal in it). Under
# ASan the daemon does not mlockall (the shadow memory is terabytes): the loop degrades with a
# warning, as with a missing permission, and the tests that check locking skip themselves.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
BUILD=${BUILD_DIR:-build-sanitize}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSPRAY_WERROR=ON \
  -DSPRAY_SANITIZE=address,undefined
cmake --build "$BUILD" -j "$JOBS"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --test-dir "$BUILD" --output-on-failure -j "$JOBS" --timeout 900 -LE 'VM|canmatrix'
