#!/usr/bin/env bash
# The field job in simulated time: spray-rigd --sim --job config/fields/demo/job.toml on Rig A
# grown to the demo boom (24 m, 8 sections of 6 ISO 04 nozzles; pump 40 L/min per 12 nozzles and
# n0 = the nozzles, as tools/bench/scaling.sh grows it). Writes out/field-job.json (the report, its
# "field" object) and out/field-job.png (the map), and prints the figures beside their floors.
# Extra arguments go to spray-rigd (e.g. --set sim.seed=2). docs/field-job.md explains the figures.
# --record OUT.gpkg also writes the as-applied record and prints the job record against the truth
# (docs/record.md); an existing OUT.gpkg of the same job is resumed.
# --real-time: the same job live (spray-rigd, spray-task, gpsd with gpsfake, the dashboard):
# tools/field-job-live.sh, docs/field-job-live.md.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--real-time" ]; then shift; exec bash tools/field-job-live.sh "$@"; fi
BUILD=${BUILD_DIR:-build}
JOB=${JOB:-config/fields/demo/job.toml}
cmake --build "$BUILD" -j2 --target spray-rigd spray-rigd-field >/dev/null
mkdir -p out
nozzles=$(/usr/bin/python3 -c "import tomllib,sys; j=tomllib.load(open(sys.argv[1],'rb')); print(j['boom']['nozzles_per_section'])" "$JOB")
n=$(/usr/bin/python3 -c "import sys,json; print(sum(json.loads(sys.argv[1])))" "$nozzles")
flow=$(/usr/bin/python3 -c "print(40.0 * $n / 12)")
sets=(--set "nozzles.per_section=$nozzles" --set 'nozzles.iso_size="04"'
      --set "sim.rig_a.pump_flow_lpm=$flow" --set "sim.rig_a.nominal_nozzles=$n"
      --set "controller.smc2.pump_flow_lpm=$flow" --set "controller.smc2.nominal_nozzles=$n"
      --set "controller.smc1.pump_flow_lpm=$flow" --set "controller.smc1.nominal_nozzles=$n")
"$BUILD/daemon/spray-rigd" --config config/rig-a.toml --sim --job "$JOB" "${sets[@]}" -q \
  --report out/field-job.json --field-map out/field-job-map.json "$@"
/usr/bin/python3 tools/fields/plot_field_job.py out/field-job-map.json out/field-job.json out/field-job.png
JOB="$JOB" /usr/bin/python3 - <<'PY'
import json, math, os, sys, tomllib
r = json.load(open("out/field-job.json"))["field"]
f = r["floor"]
print(f"\nfield job {r['job']} ({r['field_area_ha']:.2f} ha), figures from the simulator's true pose and valve states")
print("| figure | value | floor / target |\n|---|---|---|")
for v, s in sorted(r["switch_error_m"].items()):
    print(f"| switch error at {v} m/s p50 / p95 / max | {s['p50']:.2f} / {s['p95']:.2f} / {s['max']:.2f} m "
          f"(n {s['n']}, mean {s['mean_signed']:+.2f} m, unmatched {s['unmatched']}) | target p95 ≤ 0.25, max ≤ 0.5 m at 2.8 |")
# The worst 2.8 m/s switch beside the floor its line's angle to the track sets (lateral fix noise x cot).
sys.path.insert(0, "tools/reports")
from field_switch_tail import grazing
ev = [w for w in r["worst_switches"] if abs(w["speed_mps"] - 2.8) < 0.05]
if ev:
    e, widths = ev[0], tomllib.load(open(os.environ["JOB"], "rb"))["boom"]["section_widths_m"]
    cot = grazing(ev, e, widths)
    where = f"section {e['section']} {'on' if e['on'] else 'off'} at ({e['x']:.1f}, {e['y']:.1f}) m, t {e['t_s']:.0f} s"
    fl = (f"its line meets the track at {math.degrees(math.atan(1 / cot)):.1f}°: floor {r['gnss']['noise_m'] * cot:.2f} m 1σ "
          f"(lateral fix noise {r['gnss']['noise_m']:.2f} m × cot)") if cot else "no adjacent section switches on the same line"
    print(f"| worst switch at 2.8 m/s | {e['error_m']:+.2f} m, {where} | {fl} |")
print(f"| overlap | {r['overlap_pct']:.2f} % | floor {f['overlap_pct']:.2f} % (target ≤ floor + 0.3) |")
print(f"| skip | {r['skip_pct']:.2f} % | floor {f['skip_pct']:.2f} % (target ≤ floor + 0.3) |")
print(f"| outside | {r['outside_pct']:.3f} % | floor {f['outside_pct']:.3f} % (target ≤ 0.05) |")
for z in r["zones"]:
    # The target is judged against the combined floor: the one boom pressure through the valve.
    print(f"| zone {z['name']} {z['rate_lpha']:.0f} L/ha: rate error, transition | {z['rate_error_pct']:+.2f} %, "
          f"{z['transition_m']:.2f} m ({z['transitions']} crossings) | hydraulic floor {z['transition_floor_m']:.2f} m, "
          f"combined floor {z['combined_floor_m']:.2f} m (target ≤ 1.3 × combined: {1.3 * z['combined_floor_m']:.2f} m) |")
# One boom pressure: the rate error and transition it alone forces (width-weighted mean of the
# zones under the sections), and the crossings the whole boom makes at once with no section switch
# in the window (the pressure law's own response to the rate step) against their hydraulic floor.
for z in r["zones"]:
    print(f"| zone {z['name']}: one-pressure floor; step-only crossings | rate error {z['rate_error_floor_pct']:+.2f} %, "
          f"transition {z['single_pressure_floor_m']:.2f} m; {z['step_only_transition_m']:.2f} m "
          f"({z['step_only_transitions']} crossings) | hydraulic floor {z['step_only_floor_m']:.2f} m |")
print(f"| volume | {r['volume_l']:.1f} L | prescribed {r['prescribed_volume_l']:.1f} L |")
rec = json.load(open("out/field-job.json")).get("record")
if rec:  # --record OUT.gpkg: the job record against the simulator's true figures
    jr = rec["job_record"]
    ta, tv = r["sprayed_area_m2"] / 1e4, r["volume_l"]
    print(f"\nas-applied record {rec['gpkg']}: {jr['records']} records, {rec['dropped_samples']} samples dropped"
          + (f", resumed from {rec['resumed']['records']} records ({rec['resumed']['area_ha']:.4f} ha)" if rec["resumed"] else ""))
    if rec["resumed"]:  # the record holds both runs, the truth this run only
        grown = jr["treated_area_ha"] - rec["resumed"]["area_ha"]
        print(f"| resumed run | this run sprayed {ta:.4f} ha, {tv:.1f} L (true); the record's treated area grew "
              f"{rec['resumed']['area_ha']:.4f} -> {jr['treated_area_ha']:.4f} ha (+{grown:.4f} ha, "
              f"{100 * grown / r['field_area_ha']:.2f} % of the field) |")
        raise SystemExit(0)
    print("| figure | job record | true (simulator) | difference |\n|---|---|---|---|")
    print(f"| treated area | {jr['treated_area_ha']:.4f} ha | {ta:.4f} ha | {100 * (jr['treated_area_ha'] / ta - 1):+.2f} % |")
    print(f"| volume | {jr['volume_l']:.1f} L | {tv:.1f} L | {100 * (jr['volume_l'] / tv - 1):+.2f} % |")
    print(f"| applied rate mean / min / max | {jr['applied_rate_lpha']['mean']:.1f} / {jr['applied_rate_lpha']['min']:.1f} / "
          f"{jr['applied_rate_lpha']['max']:.1f} L/ha | | |")
    print(f"| product quantity | {jr['product_quantity']['amount']:.3f} {jr['product_quantity']['unit']} | | |")
PY
echo "field job: report out/field-job.json, map out/field-job.png"
