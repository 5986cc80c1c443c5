#!/bin/bash
# Wake-up latency of spray-rigd next to cyclictest (Debian rt-tests) in the same run, on the same
# machine, at the same SCHED_FIFO priority (80), interval (1000 us) and duration: benchmarks.md's
# "reference for latency" is the ratio of the two, never an absolute time alone.
#
#   tools/bench/rt_report.sh [--duration S] [--daemon PATH] [--config FILE] [--out DIR]
#                            [--concurrent]
# By default cyclictest runs first, then the daemon (each has the machine to itself, as far as
# the other is concerned); --concurrent runs them at the same time (same load, but they compete
# for 2 cores at the same priority). Needs root for SCHED_FIFO and mlockall.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
duration=10
daemon=${SPRAY_RIGD:-$(cd "$(dirname "$0")/../.." && pwd)/build/daemon/spray-rigd}
config=$root/config/rig-a.toml
out=""
concurrent=0
while [ $# -gt 0 ]; do
  case $1 in
    --duration) duration=$2; shift 2 ;;
    --daemon) daemon=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --concurrent) concurrent=1; shift ;;
    -h|--help) sed -n 2,11p "$0"; exit 0 ;;
    *) echo "rt_report.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
command -v cyclictest >/dev/null || { echo "rt_report.sh: cyclictest not found (apt-get install rt-tests)" >&2; exit 2; }
[ -x "$daemon" ] || { echo "rt_report.sh: daemon '$daemon' is not executable (--daemon)" >&2; exit 2; }
[[ $duration =~ ^[0-9]+$ ]] && [ "$duration" -gt 0 ] || { echo "rt_report.sh: --duration must be whole seconds > 0, got '$duration'" >&2; exit 2; }
[ -n "$out" ] || out=$(mktemp -d /tmp/spray-rt-bench.XXXXXX)
mkdir -p "$out"
[ "$(id -u)" -eq 0 ] || echo "rt_report.sh: not root: no SCHED_FIFO, the figures mean little" >&2

# rt-tests 1.x needed -n for clock_nanosleep; 2.x always uses it and rejects -n.
nflag=""
cyclictest --help 2>&1 | grep -qE '^ *-n ' && nflag="-n"
ct_cmd=(cyclictest -p 80 -i 1000 -D "$duration" -m $nflag -q -t 1 -h 10000
        --histfile="$out/cyclictest.hist" --json="$out/cyclictest.json")
rigd_cmd=("$daemon" --config "$config" --sim --time real --duration "$duration"
          --report "$out/spray-rigd.json" --quiet)
echo "machine: $(uname -n) $(uname -r), $(nproc) CPUs; $(date -u +%FT%TZ)"
echo "cyclictest: ${ct_cmd[*]}"
echo "spray-rigd: ${rigd_cmd[*]}"
if [ "$concurrent" -eq 1 ]; then
  "${ct_cmd[@]}" > "$out/cyclictest.out" 2>&1 & ct_pid=$!
  "${rigd_cmd[@]}" > "$out/spray-rigd.out" 2>&1
  wait "$ct_pid"
else
  "${ct_cmd[@]}" > "$out/cyclictest.out" 2>&1
  "${rigd_cmd[@]}" > "$out/spray-rigd.out" 2>&1
fi

/usr/bin/python3 - "$out" "$concurrent" <<'PY'
import json, sys
out, concurrent = sys.argv[1], sys.argv[2] == "1"
d = json.load(open(f"{out}/spray-rigd.json"))
ct = json.load(open(f"{out}/cyclictest.json"))["thread"]["0"]

# cyclictest: 1 us buckets (value v = [v, v+1) us) up to -h, the rest overflowed. Percentiles
# as the daemon's histogram reports them: the upper edge of the bucket holding the rank.
hist = sorted((int(k), v) for k, v in ct["histogram"].items())
n_ct = ct["cycles"]
overflow = n_ct - sum(v for _, v in hist)
def ct_pct(q):
    rank, acc = max(1, round(q * n_ct)), 0
    for us, c in hist:
        acc += c
        if acc >= rank:
            return float(us + 1)
    return float(ct["max"])  # in the overflow
lat = d["loop"]["wakeup_latency_us"]
rows = [("p50", lat["p50"], ct_pct(0.5)), ("p99", lat["p99"], ct_pct(0.99)),
        ("p99.9", lat["p999"], ct_pct(0.999)), ("max", lat["max"], float(ct["max"]))]
print(f"\nwake-up latency, us ({'concurrent' if concurrent else 'one after the other'}):")
print(f"  {'':6} {'spray-rigd':>11} {'cyclictest':>11} {'ratio':>7}")
for name, a, b in rows:
    print(f"  {name:6} {a:11.1f} {b:11.1f} {a / b if b > 0 else float('nan'):7.2f}")
print(f"  samples: spray-rigd {lat['samples']}, cyclictest {n_ct} "
      f"(avg {ct['avg']} us, min {ct['min']} us, {overflow} beyond the 10 ms histogram)")

# Both histograms on the same coarse, log-spaced buckets.
edges = [0, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000, float("inf")]
def coarse(pairs):
    counts = [0] * (len(edges) - 1)
    for lo, c in pairs:
        for i in range(len(edges) - 1):
            if edges[i] <= lo < edges[i + 1]:
                counts[i] += c
                break
    return counts
rd = coarse((b["lower_us"], b["count"]) for b in lat.get("histogram", []))
cc = coarse(hist + ([(10000, overflow)] if overflow else []))
if lat.get("histogram"):
    print("\nhistogram (count of wake-ups):")
    print(f"  {'us':>13} {'spray-rigd':>11} {'cyclictest':>11}")
    for i in range(len(edges) - 1):
        hi = "inf" if edges[i + 1] == float("inf") else f"{edges[i + 1]:g}"
        print(f"  {f'[{edges[i]:g}, {hi})':>13} {rd[i]:11d} {cc[i]:11d}")
else:
    print("\n(this spray-rigd's report has no latency histogram)")

loop, rt = d["loop"], d["rt"]
print(f"\nspray-rigd: {loop['cycles']} cycles, {loop['overruns']} overruns, {loop['skipped']} skipped, "
      f"CPU {loop['cpu_pct']:.2f} %, max RSS {loop['max_rss_kib']} KiB, loop heap allocations "
      f"{loop['heap_allocations']}, sched_fifo {rt['sched_fifo']} prio {rt['priority']}")
print(f"files: {out}")
PY
