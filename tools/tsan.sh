#!/usr/bin/env bash
# ThreadSanitizer over the daemon's threaded parts (CI runs it after tools/sanitize.sh): the loop
# thread, the io worker, the DDS bridge with Cyclone's threads, the systemd notifier/watchdog
# feeder, and the lock-free channels between them. Only what these need is built, in build-tsan,
# with clang: readerwriterqueue (the channels) annotates its fences for TSan only where
# __has_feature(thread_sanitizer) exists, and gcc 12 has neither that nor fence support
# (-Wtsan: "atomic_thread_fence is not supported"), so under gcc every channel would look racy.
#   1. unit tests with threads: IoWorker (a producer thread against the io worker), WatchdogFeeder
#      and SystemdNotifier, DdsBridge (Cyclone's receive and delivery threads), CoverageShareThread
#      (two share threads on one domain, each with its SPSC queues);
#   2. the real daemon: spray-rigd --sim --time real with DDS on for a few seconds;
#   3. the daemon against spray-telemetry in another process: commands accepted and rejected
#      (DDS -> io worker -> loop -> results back), and the watchdog protocol (tests/dds, notify).
# Cyclone DDS, spdlog and fuzzylite are Debian's uninstrumented builds: tools/tsan.supp may only
# name such third-party code (TSan cannot see their atomics), never ours. Any report fails.
# Under TSan the daemon does not mlockall (shadow memory), exactly as under ASan.
set -euo pipefail
cd "$(dirname "$0")/.."
[ "${SPRAY_SKIP_DEPS:-0}" = 1 ] || bash tools/install-deps.sh
BUILD=${BUILD_DIR:-build-tsan}
JOBS=${JOBS:-$(nproc)}
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
start=$(date +%s)
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSPRAY_WERROR=ON -DSPRAY_SANITIZE=thread "${launcher[@]}" >/dev/null
cmake --build "$BUILD" -j "$JOBS" --target spray-rigd spray-telemetry \
  spray_daemon_core_io_worker_test spray_daemon_core_systemd_notifier_test spray_dds_dds_bridge_test \
  spray_daemon_core_coverage_share_thread_test
built=$(date +%s)

# exitcode: any report fails the step even when the program itself would have succeeded.
export TSAN_OPTIONS="${TSAN_OPTIONS:-exitcode=66 second_deadlock_stack=1 history_size=4} suppressions=$PWD/tools/tsan.supp"
ctest --test-dir "$BUILD" --output-on-failure --timeout 300 \
  -R '^(IoWorker|WatchdogFeeder|SystemdNotifier|DdsBridgeTest|CoverageShareThread)\.'

echo "tsan: spray-rigd --sim --time real, DDS on (loopback), 5 s"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
if ! "$BUILD/daemon/spray-rigd" --config config/rig-a.toml --sim --time real --duration 5 \
    --quiet --set dds.enabled=true --set 'dds.interface="lo"' --set dds.commands_enabled=true \
    --report "$out/report.json" >"$out/log" 2>&1; then
  cat "$out/log"
  echo "tsan: FAIL: spray-rigd (exit status 66 = ThreadSanitizer report)"
  exit 1
fi
tail -n 3 "$out/log"
/usr/bin/python3 - "$out/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert r["time"] == "real" and r["loop"]["cycles"] > 1000, r["loop"]
print(f"tsan: daemon ran {r['loop']['cycles']} cycles, no report")
PY

ctest --test-dir "$BUILD" --output-on-failure --timeout 300 \
  -R '^(dds_spray_rigd_(accept|reject)|notify_watchdog_stall)$'
echo "tsan: clean (build $((built - start)) s, runs $(( $(date +%s) - built )) s)"
