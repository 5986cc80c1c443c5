#!/usr/bin/env bash
# Which in-sandbox vcan harness keeps two loops on time? Runs the HIL field pass (tests/hil/hil.sh,
# the 12-s field-pass-short: spray-rigd + spray-rig-sim on vcan0, both SCHED_FIFO) in
# user-mode-linux at 1 kHz and in the qemu VM at 250 Hz and 1 kHz, and prints one row each: the
# daemon's cycles, overruns and wake-up latency p50/p99/max, the rig's late cycles, the dose error
# (in-process: +1.72 %) and the wall time. Figures from the daemon's and the rig's own reports.
#   tools/vcan_vm/measure-harnesses.sh [BUILD_DIR] [RUNS]     (default: build, 1 run per harness)
# Env: MEASURE_HARNESSES="uml:1000 qemu:250 qemu:1000" (harness:rate pairs), VCAN_VM_CACHE,
#      MEASURE_LOGS=DIR keeps each run's console log.
# Timing is the machine's: on a loaded 2-core host every figure moves; run it when idle to
# compare harnesses, and read the load average it prints.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$(cd "${1:-$src/build}" && pwd)
runs=${2:-1}
cache=${VCAN_VM_CACHE:-$build/vcan_vm}
pairs=${MEASURE_HARNESSES:-"uml:1000 qemu:250 qemu:1000"}

payload=$(mktemp -d "${TMPDIR:-/tmp}/measure-harnesses.XXXXXX")
trap 'rm -rf "$payload"' EXIT
cp "$build/daemon/spray-rigd" "$build/tools/rig_sim/spray-rig-sim" "$build/tests/hil/hil_check" \
   "$src/config/rig-a.toml" "$src/config/rig-a.dbc" "$src/tests/hil/hil.sh" \
   "$src/tests/hil/field-pass-short.toml" "$payload/"

rows=()
for pair in $pairs; do
  h=${pair%%:*} hz=${pair##*:}
  for r in $(seq 1 "$runs"); do
    smp=2; [ "$h" = uml ] && smp=1  # UML has one CPU
    log=$(mktemp)
    t0=$(date +%s%N)
    load=$(cut -d' ' -f1 /proc/loadavg)
    set +e
    bash "$here/run-in-vm.sh" --harness "$h" --cache "$cache" --smp "$smp" --timeout 170 "$payload" \
      -- env HIL_RATE_HZ="$hz" sh ./hil.sh ./field-pass-short.toml 12 > "$log" 2>&1
    rc=$?
    set -e
    wall=$(( ($(date +%s%N) - t0) / 1000000 ))
    line=$(grep -a 'HIL-LOOP-FIGURES' "$log" | tail -1 || true)
    get() { echo "$line" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
    if [ -n "$line" ]; then
      cyc=$(get daemon_cycles) ovr=$(get daemon_overruns)
      pct=$(awk -v o="$ovr" -v c="$cyc" 'BEGIN { printf "%.1f", (c > 0 ? 100 * o / c : 0) }')
      rows+=("$(printf '| %s | %s | %s | %s / %s (%s %%) | %s | %s | %s | %s / %s | %s | %s | %s | %s |' \
        "$h" "$hz" "$smp" "$cyc" "$ovr" "$pct" "$(get daemon_p50_us)" "$(get daemon_p99_us)" \
        "$(get daemon_max_us)" "$(get rig_late)" "$(get rig_cycles)" "$(get dose_error_pct)" "$rc" \
        "$(awk -v w="$wall" 'BEGIN { print w / 1000 }')" "$load")")
    else
      rows+=("| $h | $hz | $smp | no figures (exit $rc; see below) | | | | | | | $(awk -v w="$wall" 'BEGIN { print w / 1000 }') | $load |")
      tail -30 "$log" | sed 's/^/    /' >&2
    fi
    echo "measure-harnesses: $h at $hz Hz run $r: exit $rc, ${wall} ms${line:+: $line}" >&2
    if [ -n "${MEASURE_LOGS:-}" ]; then mkdir -p "$MEASURE_LOGS"; mv "$log" "$MEASURE_LOGS/$h-$hz-$r.log"; else rm -f "$log"; fi
  done
done
echo
echo "12-s HIL field pass (spray-rigd + spray-rig-sim on vcan0), $(nproc) host CPUs, $(date -u +%Y-%m-%dT%H:%MZ)"
echo
echo "| harness | loop Hz | guest CPUs | daemon cycles / overruns | wake-up p50 µs | p99 µs | max µs | rig late / cycles | dose error % | exit | wall s | host load |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
printf '%s\n' "${rows[@]}"
