#!/bin/bash
# Wake-up latency of spray-rigd next to cyclictest (Debian rt-tests) in the same run, on the same
# machine, at the same SCHED_FIFO priority (80), interval (1000 us) and duration: benchmarks.md's
# "reference for latency" is the ratio of the two, never an absolute time alone. The daemon runs
# twice: with its PM QoS request (loop.cpu_dma_latency_us = 0, the default: no deep idle states
# while the loop runs, as cyclictest itself holds) and without it (-1), so the table shows what
# the request is worth on this machine.
#
#   tools/bench/rt_report.sh [--duration S] [--daemon PATH] [--config FILE] [--out DIR]
#                            [--no-dds] [--concurrent]
# By default cyclictest runs first, then each daemon run (each has the machine to itself, as far
# as the others are concerned); --concurrent runs cyclictest and the PM QoS run at the same time
# (same load, but they compete for 2 cores at the same priority; cyclictest's own request then
# covers the daemon too, so the run without PM QoS stays one after the other). DDS is on
# (dds.enabled = true, loopback) unless --no-dds. Needs root for SCHED_FIFO and mlockall.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
duration=10
daemon=${SPRAY_RIGD:-$(cd "$(dirname "$0")/../.." && pwd)/build/daemon/spray-rigd}
config=$root/config/rig-a.toml
out=""
concurrent=0
dds=true
while [ $# -gt 0 ]; do
  case $1 in
    --duration) duration=$2; shift 2 ;;
    --daemon) daemon=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-dds) dds=false; shift ;;
    --concurrent) concurrent=1; shift ;;
    -h|--help) sed -n 2,16p "$0"; exit 0 ;;
    *) echo "rt_report.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
command -v cyclictest >/dev/null || { echo "rt_report.sh: cyclictest not found (apt-get install rt-tests)" >&2; exit 2; }
[ -x "$daemon" ] || { echo "rt_report.sh: daemon '$daemon' is not executable (--daemon)" >&2; exit 2; }
[[ $duration =~ ^[0-9]+$ ]] && [ "$duration" -gt 0 ] || { echo "rt_report.sh: --duration must be whole seconds > 0, got '$duration'" >&2; exit 2; }
[ -n "$out" ] || out=$(mktemp -d /tmp/spray-rt-bench.XXXXXX)
mkdir -p "$out"
[ "$(id -u)" -eq 0 ] || echo "rt_report.sh: not root: no SCHED_FIFO, the figures mean little" >&2
[ -w /dev/cpu_dma_latency ] || echo "rt_report.sh: /dev/cpu_dma_latency not writable: the PM QoS run holds no request (see its warning)" >&2

# rt-tests 1.x needed -n for clock_nanosleep; 2.x always uses it and rejects -n.
nflag=""
cyclictest --help 2>&1 | grep -qE '^ *-n ' && nflag="-n"
ct_cmd=(cyclictest -p 80 -i 1000 -D "$duration" -m $nflag -q -t 1 -h 10000
        --histfile="$out/cyclictest.hist" --json="$out/cyclictest.json")
rigd_cmd=("$daemon" --config "$config" --sim --time real --duration "$duration"
          --set "dds.enabled=$dds" --quiet)
qos_cmd=("${rigd_cmd[@]}" --set loop.cpu_dma_latency_us=0 --report "$out/spray-rigd.json")
noqos_cmd=("${rigd_cmd[@]}" --set loop.cpu_dma_latency_us=-1 --report "$out/spray-rigd-no-pmqos.json")
echo "machine: $(uname -n) $(uname -r), $(nproc) CPUs; $(date -u +%FT%TZ)"
echo "cyclictest: ${ct_cmd[*]}"
echo "spray-rigd: ${qos_cmd[*]}"
echo "spray-rigd: ${noqos_cmd[*]}"
# cyclictest's own CPU (getrusage of the child over its wall time): what one thread waking at
# 1 kHz costs on this machine, the floor under the daemon's CPU figure.
ct_cpu=(/usr/bin/python3 -c 'import json, resource, subprocess, sys, time
t = time.monotonic(); rc = subprocess.call(sys.argv[2:], stdout=sys.stdout, stderr=sys.stderr)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
json.dump({"cpu_pct": 100 * (r.ru_utime + r.ru_stime) / (time.monotonic() - t)}, open(sys.argv[1], "w"))
sys.exit(rc)' "$out/cyclictest-cpu.json")
if [ "$concurrent" -eq 1 ]; then
  "${ct_cpu[@]}" "${ct_cmd[@]}" > "$out/cyclictest.out" 2>&1 & ct_pid=$!
  "${qos_cmd[@]}" > "$out/spray-rigd.out" 2>&1
  wait "$ct_pid"
else
  "${ct_cpu[@]}" "${ct_cmd[@]}" > "$out/cyclictest.out" 2>&1
  "${qos_cmd[@]}" > "$out/spray-rigd.out" 2>&1
fi
"${noqos_cmd[@]}" > "$out/spray-rigd-no-pmqos.out" 2>&1
grep -h "cpu_dma_latency" "$out/spray-rigd.out" "$out/spray-rigd-no-pmqos.out" || true

/usr/bin/python3 - "$out" "$concurrent" "$dds" <<'PY'
import json, sys
out, concurrent, dds = sys.argv[1], sys.argv[2] == "1", sys.argv[3] == "true"
d = json.load(open(f"{out}/spray-rigd.json"))
d0 = json.load(open(f"{out}/spray-rigd-no-pmqos.json"))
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
lat, lat0 = d["loop"]["wakeup_latency_us"], d0["loop"]["wakeup_latency_us"]
held = d["rt"].get("cpu_dma_latency_us", -1)
rows = [("p50", "p50", 0.5), ("p99", "p99", 0.99), ("p99.9", "p999", 0.999), ("max", "max", None)]
print(f"\nwake-up latency, us ({'cyclictest concurrent with the PM QoS run' if concurrent else 'one after the other'}; "
      f"DDS {'on' if dds else 'off'}; PM QoS request held: {f'{held} us' if held >= 0 else 'NONE'}):")
print(f"  {'':6} {'PM QoS':>9} {'no PM QoS':>10} {'cyclictest':>11} {'ratio':>7} {'ratio no QoS':>13}")
for name, key, q in rows:
    b = ct_pct(q) if q is not None else float(ct["max"])
    a, a0 = lat[key], lat0[key]
    r = lambda x: x / b if b > 0 else float("nan")
    print(f"  {name:6} {a:9.1f} {a0:10.1f} {b:11.1f} {r(a):7.2f} {r(a0):13.2f}")
print(f"  samples: spray-rigd {lat['samples']} / {lat0['samples']}, cyclictest {n_ct} "
      f"(avg {ct['avg']} us, min {ct['min']} us, {overflow} beyond the 10 ms histogram)")

# The histograms on the same coarse, log-spaced buckets.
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
rd0 = coarse((b["lower_us"], b["count"]) for b in lat0.get("histogram", []))
cc = coarse(hist + ([(10000, overflow)] if overflow else []))
if lat.get("histogram"):
    print("\nhistogram (count of wake-ups):")
    print(f"  {'us':>13} {'PM QoS':>9} {'no PM QoS':>10} {'cyclictest':>11}")
    for i in range(len(edges) - 1):
        hi = "inf" if edges[i + 1] == float("inf") else f"{edges[i + 1]:g}"
        print(f"  {f'[{edges[i]:g}, {hi})':>13} {rd[i]:9d} {rd0[i]:10d} {cc[i]:11d}")
else:
    print("\n(this spray-rigd's report has no latency histogram)")

print()
for label, r in (("PM QoS", d), ("no PM QoS", d0)):
    loop, rt = r["loop"], r["rt"]
    io = r.get("io_thread", {}).get("wakeups_per_s")
    print(f"spray-rigd ({label}): {loop['cycles']} cycles, {loop['overruns']} overruns, {loop['skipped']} skipped, "
          f"CPU {loop['cpu_pct']:.2f} %, max RSS {loop['max_rss_kib']} KiB, loop heap allocations "
          f"{loop['heap_allocations']}, sched_fifo {rt['sched_fifo']} prio {rt['priority']}, "
          f"cpu_dma_latency {rt.get('cpu_dma_latency_us', -1)} us"
          + (f", io thread {io:.0f} wake-ups/s" if io is not None else ""))
try:
    ct_cpu = json.load(open(f"{out}/cyclictest-cpu.json"))["cpu_pct"]
    print(f"cyclictest (own CPU, the floor of one thread waking at 1 kHz here): CPU {ct_cpu:.2f} %")
except (OSError, ValueError, KeyError):
    pass
print(f"files: {out}")
PY
