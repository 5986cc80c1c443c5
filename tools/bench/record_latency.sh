#!/bin/bash
# The as-applied writer's effect on the loop's wake-up latency: the field job (spray-rigd-field
# --sim --job, real time, SCHED_FIFO 80, 1 kHz) without and with --record, alternated in rounds
# within one run of this script, so both see the same machine; the figure is the ratio with /
# without (benchmarks.md: a latency is reported beside a reference, never alone). cyclictest
# (same priority and interval) runs once first as the machine's reference. The writer is a thread
# of its own (SQLite, WAL, synchronous=FULL, one transaction per 1 s interval); the loop hands it
# samples through a lock-free SPSC queue. Each round with --record starts on a fresh GeoPackage.
#
#   tools/bench/record_latency.sh [--duration S] [--rounds N] [--daemon PATH] [--job FILE]
#                                 [--out DIR] [--no-cyclictest]
# Percentiles pool the rounds' histograms (the daemon's buckets: 1 us, log-spaced above; the
# bucket holding the rank, its lower edge); max is the largest of the rounds. Needs root for
# SCHED_FIFO and mlockall. The demo job's boom is 8 sections (8 records/s while spraying); the
# first ~8 s of its route are outside the field, so use --duration ≥ 20.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
duration=30
rounds=2
daemon=${SPRAY_RIGD_FIELD:-$root/build/daemon/spray-rigd-field}
job=$root/config/fields/demo/job.toml
out=""
cyclic=1
while [ $# -gt 0 ]; do
  case $1 in
    --duration) duration=$2; shift 2 ;;
    --rounds) rounds=$2; shift 2 ;;
    --daemon) daemon=$2; shift 2 ;;
    --job) job=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-cyclictest) cyclic=0; shift ;;
    -h|--help) sed -n 2,16p "$0"; exit 0 ;;
    *) echo "record_latency.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$daemon" ] || { echo "record_latency.sh: '$daemon' is not executable (cmake --build build --target spray-rigd-field, or --daemon)" >&2; exit 2; }
[[ $duration =~ ^[0-9]+$ ]] && [ "$duration" -ge 5 ] || { echo "record_latency.sh: --duration must be whole seconds >= 5, got '$duration'" >&2; exit 2; }
[[ $rounds =~ ^[0-9]+$ ]] && [ "$rounds" -ge 1 ] || { echo "record_latency.sh: --rounds must be >= 1, got '$rounds'" >&2; exit 2; }
if [ "$cyclic" -eq 1 ] && ! command -v cyclictest >/dev/null; then
  echo "record_latency.sh: cyclictest not found (apt-get install rt-tests): no reference column" >&2
  cyclic=0
fi
[ -n "$out" ] || out=$(mktemp -d /tmp/spray-record-latency.XXXXXX)
mkdir -p "$out"
[ "$(id -u)" -eq 0 ] || echo "record_latency.sh: not root: no SCHED_FIFO, the figures mean little" >&2

# tools/field-job.sh's boom: the pump and the laws grown with the job's nozzles.
nozzles=$(/usr/bin/python3 -c "import tomllib,sys; print(tomllib.load(open(sys.argv[1],'rb'))['boom']['nozzles_per_section'])" "$job")
n=$(/usr/bin/python3 -c "import sys,json; print(sum(json.loads(sys.argv[1])))" "$nozzles")
flow=$(/usr/bin/python3 -c "print(40.0 * $n / 12)")
cmd=("$daemon" --config "$root/config/rig-a.toml" --sim --time real --job "$job" --duration "$duration" --quiet
     --set "nozzles.per_section=$nozzles" --set 'nozzles.iso_size="04"'
     --set "sim.rig_a.pump_flow_lpm=$flow" --set "sim.rig_a.nominal_nozzles=$n"
     --set "controller.smc2.pump_flow_lpm=$flow" --set "controller.smc2.nominal_nozzles=$n")
echo "machine: $(uname -n) $(uname -r), $(nproc) CPUs, load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u +%FT%TZ)"
echo "spray-rigd-field: ${cmd[*]} [--record FILE]"
if [ "$cyclic" -eq 1 ]; then
  nflag=""
  cyclictest --help 2>&1 | grep -qE '^ *-n ' && nflag="-n"
  cyclictest -p 80 -i 1000 -D "$duration" -m $nflag -q -t 1 -h 10000 --json="$out/cyclictest.json" > "$out/cyclictest.out" 2>&1
fi
for r in $(seq 1 "$rounds"); do
  "${cmd[@]}" --report "$out/without-$r.json" > "$out/without-$r.out" 2>&1
  rm -f "$out/with-$r.gpkg"
  "${cmd[@]}" --record "$out/with-$r.gpkg" --report "$out/with-$r.json" > "$out/with-$r.out" 2>&1
done

/usr/bin/python3 - "$out" "$rounds" "$cyclic" <<'PY'
import json, os, sys
out, rounds, cyclic = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
runs = {k: [json.load(open(f"{out}/{k}-{r}.json")) for r in range(1, rounds + 1)] for k in ("without", "with")}

def pooled(reports):
    hist = {}
    for rep in reports:
        for b in rep["loop"]["wakeup_latency_us"]["histogram"]:
            hist[b["lower_us"]] = hist.get(b["lower_us"], 0) + b["count"]
    pairs = sorted(hist.items())
    n = sum(c for _, c in pairs)
    def pct(q):
        rank, acc = max(1, round(q * n)), 0
        for lo, c in pairs:
            acc += c
            if acc >= rank:
                return lo
        return pairs[-1][0]
    return {"p50": pct(0.5), "p99": pct(0.99), "p999": pct(0.999),
            "max": max(rep["loop"]["wakeup_latency_us"]["max"] for rep in reports), "samples": n}

a, b = pooled(runs["without"]), pooled(runs["with"])
ct = None
if cyclic and os.path.exists(f"{out}/cyclictest.json"):
    t = json.load(open(f"{out}/cyclictest.json"))["thread"]["0"]
    hist = sorted((int(k), v) for k, v in t["histogram"].items())
    def ct_pct(q):
        rank, acc = max(1, round(q * t["cycles"])), 0
        for us, c in hist:
            acc += c
            if acc >= rank:
                return float(us)
        return float(t["max"])
    ct = {"p50": ct_pct(0.5), "p99": ct_pct(0.99), "p999": ct_pct(0.999), "max": float(t["max"])}
print(f"\nwake-up latency, us ({rounds} rounds of {runs['with'][0]['duration_s']:.0f} s each way, alternated):")
head = f"  {'':6} {'without':>9} {'with record':>12} {'ratio':>7}"
print(head + (f" {'cyclictest':>11}" if ct else ""))
for name, key in (("p50", "p50"), ("p99", "p99"), ("p99.9", "p999"), ("max", "max")):
    r = b[key] / a[key] if a[key] > 0 else float("nan")
    print(f"  {name:6} {a[key]:9.1f} {b[key]:12.1f} {r:7.2f}" + (f" {ct[key]:11.1f}" if ct else ""))
print(f"  samples: {a['samples']} / {b['samples']}")
cpu = lambda k: sum(x["loop"]["cpu_pct"] for x in runs[k]) / rounds
rec = [x["record"] for x in runs["with"]]
written = sum(x["written"] for x in rec)
dur = sum(x["duration_s"] for x in runs["with"])
print(f"process CPU: without {cpu('without'):.2f} %, with record {cpu('with'):.2f} % of one core "
      f"(the difference is the writer's: {cpu('with') - cpu('without'):+.2f} %)")
print(f"records written: {written} in {dur:.0f} s ({written / dur:.1f} /s), samples dropped at the queue: "
      f"{sum(x['dropped_samples'] for x in rec)}; overruns without / with: "
      f"{sum(x['loop']['overruns'] for x in runs['without'])} / {sum(x['loop']['overruns'] for x in runs['with'])}")
print(f"files: {out}")
PY
