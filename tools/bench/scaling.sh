#!/usr/bin/env bash
# Scaling table (issue 9 item 6): the cost of one control cycle and the daemon's CPU against the
# number of boom sections (1, 4, 16, 64) and the telemetry rate (10, 100, 1000 Hz), Rig A, smc2,
# DDS on (loopback, no reader), the step scenario (every section open).
#
#   tools/bench/scaling.sh [--daemon PATH] [--real-s S] [--repeats N] [--out DIR]
#
# Per point:
#   sim ns/cycle  a timed simulated run of step-rig-a held for 100 s (100 000 cycles): wall time /
#                 cycles, best of N (default 3; the machine is shared, the best is the least disturbed). That is the whole ControlLoop::cycle path (RigIo decode,
#                 filters, observer, law, supervisor, encode) plus the simulated rig stepping in
#                 the same thread, plus the io thread's share (telemetry, DDS) on the other core;
#   RT work       loop.cycle_work_us p50 / p99 of a real-time run (S s, default 5, SCHED_FIFO):
#                 wake-up to work done of the loop thread;
#   RT CPU %      loop.cpu_pct of that run (process CPU time / wall time, all threads).
# Sections: 1 x 12, 4 x 3, 16 x 1 and 64 x 1 nozzles (a section has at least one nozzle). The
# simulated boom grows with its nozzles: pump flow 40 L/min per 12 nozzles and n0 = the nozzle
# count, in the rig and in smc2's section-aware map, so every point runs the same pressures (a
# 40 L/min pump cannot hold 2 bar on 64 ISO 03 nozzles). Section masks are 64-bit end to end
# (the DBC's 8-byte SectionCommand/SectionFeedback); a count the configuration refuses is
# reported as such.
# Prints the table, writes DIR/scaling.json (DIR default out/).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
daemon=${SPRAY_RIGD:-$root/build/daemon/spray-rigd}
real_s=5 repeats=3 out=$root/out
while [ $# -gt 0 ]; do
  case $1 in
    --daemon) daemon=$2; shift 2 ;;
    --real-s) real_s=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n 2,23p "$0"; exit 0 ;;
    *) echo "scaling.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -x "$daemon" ] || { echo "scaling.sh: '$daemon' is not executable (cmake --build build --target spray-rigd)" >&2; exit 2; }
mkdir -p "$out"
work=$(mktemp -d /tmp/spray-scaling.XXXXXX)
trap 'rm -rf "$work"' EXIT
export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
config=$root/config/rig-a.toml
scenario=$root/config/scenarios/step-rig-a.toml
sections_list="1 4 16 64"
rates="10 100 1000"
per_section() {  # N sections -> the nozzles.per_section array
  case $1 in
    1) echo "[12]" ;; 4) echo "[3,3,3,3]" ;;
    *) local a="" i; for ((i = 0; i < $1; i++)); do a+="${a:+,}1"; done; echo "[$a]" ;;
  esac
}
echo "scaling: $(uname -n) $(uname -r), $(nproc) CPUs, load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u +%FT%TZ)"
rows=()
for n in $sections_list; do
  ps=$(per_section "$n")
  for hz in $rates; do
    tag=s${n}-t${hz}
    nozzles=$(/usr/bin/python3 -c "import json,sys; print(sum(json.loads(sys.argv[1])))" "$ps")
    flow=$(/usr/bin/python3 -c "print(40.0 * $nozzles / 12)")
    sets=(--set "nozzles.per_section=$ps" --set "loop.telemetry_rate_hz=$hz" --set dds.enabled=true
          --set controller.active=smc2
          --set "sim.rig_a.pump_flow_lpm=$flow" --set "sim.rig_a.nominal_nozzles=$nozzles"
          --set "controller.smc2.pump_flow_lpm=$flow" --set "controller.smc2.nominal_nozzles=$nozzles")
    if ! "$daemon" --config "$config" "${sets[@]}" --check-config >"$work/$tag.check" 2>&1; then
      msg=$(grep -m1 -i 'error' "$work/$tag.check" || head -1 "$work/$tag.check")
      echo "  $n sections, $hz Hz: refused: $msg" >&2
      rows+=("{\"sections\": $n, \"telemetry_hz\": $hz, \"supported\": false, \"error\": $(printf '%s' "$msg" | /usr/bin/python3 -c 'import json,sys; print(json.dumps(sys.stdin.read()))')}")
      continue
    fi
    for ((r = 1; r <= repeats; r++)); do
      "$daemon" --config "$config" "${sets[@]}" --sim --scenario "$scenario" --duration 100 --report "$work/$tag-sim$r.json" \
        --quiet >"$work/$tag-sim$r.out" 2>&1 || { cat "$work/$tag-sim$r.out"; exit 1; }
    done
    "$daemon" --config "$config" "${sets[@]}" --sim --time real --duration "$real_s" --scenario "$scenario" \
      --report "$work/$tag-rt.json" --quiet >"$work/$tag-rt.out" 2>&1 || { cat "$work/$tag-rt.out"; exit 1; }
    row=$(/usr/bin/python3 - "$work" "$tag" "$repeats" "$n" "$hz" "$ps" <<'PY'
import json, sys
work, tag, repeats, n, hz, ps = sys.argv[1:]
sims = [json.load(open(f"{work}/{tag}-sim{r}.json")) for r in range(1, int(repeats) + 1)]
ns = [s["wall_s"] * 1e9 / s["loop"]["cycles"] for s in sims]
rt = json.load(open(f"{work}/{tag}-rt.json"))
l = rt["loop"]
print(json.dumps({"sections": int(n), "telemetry_hz": int(hz), "supported": True,
                  "nozzles": sum(json.loads(ps)), "sim_ns_per_cycle": round(min(ns)),
                  "sim_ns_per_cycle_runs": [round(x) for x in ns], "sim_cycles": sims[0]["loop"]["cycles"],
                  "sim_telemetry_dropped": sims[0]["loop"].get("telemetry_dropped"),
                  "rt_work_us_p50": l["cycle_work_us"]["p50"], "rt_work_us_p99": l["cycle_work_us"]["p99"],
                  "rt_cpu_pct": l["cpu_pct"], "rt_cycles": l["cycles"], "rt_overruns": l["overruns"],
                  "rt_telemetry_dropped": l.get("telemetry_dropped"), "rt_max_rss_kib": l["max_rss_kib"],
                  "sched_fifo": rt["rt"]["sched_fifo"]}))
PY
)
    rows+=("$row")
    echo "  $n sections, $hz Hz: $row" | cut -c1-160 >&2
  done
done
(IFS=$'\n'; echo "${rows[*]}") > "$work/rows.jsonl"
/usr/bin/python3 - "$work/rows.jsonl" "$out/scaling.json" "$real_s" "$repeats" <<'PY'
import json, sys, socket, platform, os, datetime
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
real_s, repeats = sys.argv[3], sys.argv[4]
res = {"date": datetime.datetime.utcnow().strftime("%Y-%m-%dT%H:%M:%SZ"),
       "machine": f"{socket.gethostname()} {platform.release()}, {os.cpu_count()} CPUs",
       "load_avg": open("/proc/loadavg").read().split()[:3],
       "command": "tools/bench/scaling.sh", "scenario": "step-rig-a, smc2, DDS on (loopback, no reader)",
       "boom": "pump flow 40 L/min per 12 nozzles, n0 = nozzles (rig and smc2 map)",
       "real_time_s": float(real_s), "repeats": int(repeats), "rows": rows}
json.dump(res, open(sys.argv[2], "w"), indent=2)
print("\n| sections (nozzles) | telemetry Hz | sim ns/cycle (best of %s) | RT work p50 / p99 us | RT CPU %% | RT overruns | telemetry dropped (sim / RT) |" % repeats)
print("|---|---|---|---|---|---|---|")
for r in rows:
    if not r["supported"]:
        print(f"| {r['sections']} | {r['telemetry_hz']} | not supported: {r['error']} | | | | |")
        continue
    print(f"| {r['sections']} ({r['nozzles']}) | {r['telemetry_hz']} | {r['sim_ns_per_cycle']} | "
          f"{r['rt_work_us_p50']:.1f} / {r['rt_work_us_p99']:.1f} | {r['rt_cpu_pct']:.2f} | {r['rt_overruns']} | "
          f"{r['sim_telemetry_dropped']} / {r['rt_telemetry_dropped']} |")
print(f"\nscaling: {sys.argv[2]}")
PY
