#!/usr/bin/env bash
# Generates PERFORMANCE.md at the repository root (issue 9 item 8): never edit that file by hand,
# rerun this. It runs the quick measurements itself (about 2-3 minutes on 2 cores) and includes
# the long runs from their JSON files when present, each with the command that regenerates it:
#   quick, run here:   spray-rigd --sim --time real (6 s, DDS on): wake-up latency, overruns, CPU,
#                      max RSS, VmLck, loop.sensor_to_command_us, and spray-telemetry --stats
#                      beside it (telemetry rate and gaps); a simulated field pass (time
#                      factor); tools/bench/rt_report.sh (cyclictest ratio);
#                      build/tools/bench/spray-bench-control-step; tools/bench/scaling.sh;
#                      tools/reports/sections.py (section changes, simulated time)
#   long, read:        out/fuzz-summary.json (tools/fuzz.sh --runs 1000000), out/soak.json
#                      (tools/soak.sh), out/hil-faults.json (ctest -R hil_faults),
#                      out/dashboard-figures.json (the dashboard's figures), out/tune-bus.json
#                      (ctest -R tune_bus)
#
#   bash tools/perf/make-performance.sh [--build build] [--out out] [--skip-scaling] [--render-only]
# --skip-scaling reuses out/scaling.json; --render-only reuses every quick figure of the last run
# (out/perf/) and only takes in the long runs' JSON again. Needs root for SCHED_FIFO (as the daemon on the vehicle).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build out=$root/out skip_scaling=0 render_only=0
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$(cd "$2" && pwd); shift 2 ;;
    --out) out=$2; shift 2 ;;
    --skip-scaling) skip_scaling=1; shift ;;
    --render-only) render_only=1; shift ;;
    -h|--help) sed -n 2,17p "$0"; exit 0 ;;
    *) echo "make-performance.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
mkdir -p "$out/perf"
out=$(cd "$out" && pwd)
if [ "$render_only" -eq 1 ]; then
  python3 "$root/tools/perf/render_performance.py" --root "$root" --out "$out" > "$out/PERFORMANCE.md.new" && mv "$out/PERFORMANCE.md.new" "$root/PERFORMANCE.md"
  echo "make-performance: wrote $root/PERFORMANCE.md (quick figures of $(date -u -r "$out/perf/realtime.json" +%FT%TZ))"
  exit 0
fi
d=$build/daemon/spray-rigd
bench=$build/tools/bench/spray-bench-control-step
for f in "$d" "$bench"; do
  [ -x "$f" ] || { echo "make-performance.sh: $f missing (cmake --build $build --target spray-rigd spray-bench-control-step)" >&2; exit 2; }
done
export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
cfg=$root/config/rig-a.toml
p=$out/perf
echo "make-performance: $(uname -n), $(date -u +%FT%TZ)"

# 1. The 6-s real-time run with DDS on; VmLck/VmRSS sampled from /proc while it runs (the
#    report has the max RSS; VmLck is what mlockall locked).
echo "make-performance: real-time run (6 s, DDS on)"
"$d" --config "$cfg" --sim --time real --duration 6 --set dds.enabled=true \
  --report "$p/realtime.json" --quiet > "$p/realtime.out" 2>&1 &
pid=$!
# Telemetry over DDS as a subscriber sees it: spray-telemetry, a separate process (at SCHED_FIFO
# 10 as in the dds tests: a normal process on a loaded 2-core host measures the scheduler), 4 s
# from 1 s after the start.
telemetry=$build/tools/spray_telemetry/spray-telemetry
rm -f "$p/telemetry-stats.txt"
if [ -x "$telemetry" ]; then
  chrt_prefix=()
  if [ "$(id -u)" -eq 0 ] && command -v chrt > /dev/null; then chrt_prefix=(chrt -f 10); fi
  (sleep 1; "${chrt_prefix[@]}" "$telemetry" --stats --duration 4 --quiet > "$p/telemetry-stats.txt" 2>&1) &
  tpid=$!
fi
: > "$p/realtime-proc.txt"
while kill -0 "$pid" 2>/dev/null; do
  grep -E '^(VmRSS|VmHWM|VmLck|Threads):' "/proc/$pid/status" 2>/dev/null | tr '\n' ' ' >> "$p/realtime-proc.txt" || true
  echo >> "$p/realtime-proc.txt"
  sleep 0.5
done
wait "$pid" || { cat "$p/realtime.out"; exit 1; }
[ -z "${tpid:-}" ] || wait "$tpid" || true

# 2. Simulated time: the field pass, for the simulated-time factor.
echo "make-performance: simulated field pass"
"$d" --config "$cfg" --sim --scenario "$root/config/scenarios/field-pass.toml" --report "$p/field-pass-sim.json" \
  --quiet > "$p/field-pass-sim.out" 2>&1

# 3. cyclictest against the daemon in the same run.
#    Three runs a minute apart (RT_RUNS): on a VM the figures move with its neighbours.
rt_runs=${RT_RUNS:-3}
rm -f "$p"/rt_report*.out
for k in $(seq 1 "$rt_runs"); do
  echo "make-performance: rt_report.sh run $k of $rt_runs (cyclictest, then the daemon with and without PM QoS, 10 s each)"
  f=$p/rt_report.out; [ "$k" -eq 1 ] || f=$p/rt_report-$k.out
  SPRAY_RIGD=$d bash "$root/tools/bench/rt_report.sh" --duration 10 --out "$p/rt$k" > "$f" 2>&1 ||
    { cat "$f"; exit 1; }
  [ "$k" -eq "$rt_runs" ] || sleep 30
done

# 4. Control step cost.
echo "make-performance: control step benchmark"
"$bench" --benchmark_format=json --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  > "$p/control-step.json" 2> "$p/control-step.err"

# 5. Scaling table.
if [ "$skip_scaling" -eq 0 ] || [ ! -f "$out/scaling.json" ]; then
  echo "make-performance: scaling table"
  SPRAY_RIGD=$d bash "$root/tools/bench/scaling.sh" --out "$out" > "$p/scaling.out" 2>&1 || { cat "$p/scaling.out"; exit 1; }
fi

# 6. Section changes (benchmarks.md scenario 4), simulated time.
echo "make-performance: section changes"
/usr/bin/python3 "$root/tools/reports/sections.py" --rigd "$d" --json "$p/sections.json" > "$p/sections.md"

cp /proc/loadavg "$p/loadavg"  # the load at the end of the quick measurements, for the page
python3 "$root/tools/perf/render_performance.py" --root "$root" --out "$out" > "$out/PERFORMANCE.md.new" && mv "$out/PERFORMANCE.md.new" "$root/PERFORMANCE.md"
echo "make-performance: wrote $root/PERFORMANCE.md"
