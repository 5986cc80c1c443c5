#!/usr/bin/env bash
# The field job in real time: spray-rigd --sim --time real drives the job's route speed profile,
# gpsfake replays into a private gpsd the NMEA that spray-nmea wrote along the same route (with
# a fix loss and an RTK-float stretch), and spray-task switches the sections over DDS. The checks
# read spray-task's log (states, commands, the daemon's section feedback with the odometer from
# the daemon's ground speed): sections switch; the fix loss raises the fault and the valves are
# shut within the job's hold distance; the float fix warns; the restored fix resumes spraying.
# spray-task writes the as-applied record (--record): the GeoPackage is checked against the
# daemon's report (integrity, records, job record, treated area and volume within 5 %).
# Behaviour only: no check on how long anything took.
#   field_live_test.sh --daemon BIN --task BIN --nmea BIN --config TOML --job TOML [--out DIR]
#                      [--lose T:DUR] [--degrade T:DUR:QUALITY:SIGMA] [--duration S]
#                      [--expect-rate L/HA] [--min-switches N] [--task-arg ARG]...
# (--task-arg --plain-commands: the fallback, for its figures; the time-tagged checks are skipped)
# The daemon's boom is the job's (nozzles per section, the pump grown with the nozzles as
# tools/bench/scaling.sh does).
set -euo pipefail
out=""
lose=19:3
degrade=67:3:rtk_float:0.15
duration=""
expect_rate=""
min_switches=3
task_args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --lose) lose=$2; shift 2 ;;
    --degrade) degrade=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --expect-rate) expect_rate=$2; shift 2 ;;
    --min-switches) min_switches=$2; shift 2 ;;
    --task-arg) task_args+=("$2"); shift 2 ;;
    --daemon) daemon=$2; shift 2 ;;
    --task) task=$2; shift 2 ;;
    --nmea) nmea=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --job) job=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "unknown argument $1"; exit 2 ;;
  esac
done
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -- "-$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done
  # A process group that outlives SIGTERM (gpsd under gpsfake) must not hold the test until
  # ctest's timeout: SIGKILL what is left after 3 s, then reap.
  for _ in $(seq 30); do
    left=0
    for p in "${pids[@]}"; do pgrep -g "$p" >/dev/null 2>&1 && left=1; done
    [[ $left = 0 ]] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -KILL -- "-$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [[ -n $out ]]; then mkdir -p "$out"; cp "$tmp"/* "$out"/ 2>/dev/null || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
PATH=$PATH:/usr/sbin   # gpsfake starts gpsd

# Default (the test strip): the fix is lost 19 s in (inside the west zone) for 3 s, and is RTK
# float (15 cm) for 3 s on the way back; that job requires float and holds 2 m.
"$nmea" --job "$job" --out "$tmp/route.nmea" --scenario "$tmp/route-scenario.toml" --lead-in 5 \
  --lose "$lose" --degrade "$degrade" >"$tmp/nmea.log" 2>&1 || fail "spray-nmea"
[[ -n $duration ]] || duration=$(/usr/bin/python3 -c "import tomllib; print(tomllib.load(open('$tmp/route-scenario.toml','rb'))['scenario']['duration_s'])")
readarray -t sets < <(/usr/bin/python3 - "$job" <<'PY'
import sys, tomllib
boom = tomllib.load(open(sys.argv[1], "rb"))["boom"]
ps = boom.get("nozzles_per_section") or [3] * len(boom["section_widths_m"])
n = sum(ps); flow = 40.0 * n / 12
for s in (f"nozzles.per_section=[{','.join(map(str, ps))}]", f"sim.rig_a.pump_flow_lpm={flow}",
          f"sim.rig_a.nominal_nozzles={n}", f"controller.smc2.pump_flow_lpm={flow}", f"controller.smc2.nominal_nozzles={n}"):
    print("--set"); print(s)
PY
)
domain=$((230 - $$ % 20))
gport=$(free_port)

setsid "$task" --job "$job" --gpsd 127.0.0.1:$gport --domain $domain --state-hz 10 \
  --log "$tmp/task.jsonl" --record "$tmp/record.gpkg" "${task_args[@]}" >"$tmp/task.log" 2>&1 &
pids+=($!)
task_pid=$!
# gpsd and the daemon start together: both clocks begin with the route's standing lead-in.
setsid gpsfake -q -1 -c 0.025 -P $gport "$tmp/route.nmea" >"$tmp/gpsfake.log" 2>&1 &
pids+=($!)
"$daemon" --config "$config" --sim --time real --scenario "$tmp/route-scenario.toml" --quiet \
  --duration "$duration" "${sets[@]}" --set dds.enabled=true --set dds.commands_enabled=true --set dds.domain=$domain \
  --report "$tmp/report.json" >"$tmp/daemon.log" 2>&1 || fail "spray-rigd"
kill -- "-${pids[0]}" 2>/dev/null || true
# spray-task closes the record (the open interval, the job record) before it exits.
task_rc=0
wait "$task_pid" || task_rc=$?
[[ $task_rc = 0 ]] || fail "spray-task exited with $task_rc"
echo "ran ${duration} s of the route in real time"

plain=0
[[ " ${task_args[*]} " == *" --plain-commands "* ]] && plain=1
/usr/bin/python3 - "$tmp/task.jsonl" "$job" "$min_switches" "$expect_rate" "$plain" <<'PY' || fail "field-job behaviour"
import json, sys, tomllib
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
job = tomllib.load(open(sys.argv[2], "rb"))
min_switches = int(sys.argv[3])
expect_rate = float(sys.argv[4]) if sys.argv[4] else None
plain = sys.argv[5] == "1"
hold = job["gnss"]["hold_distance_m"]
states = [r for r in rows if r["event"] == "state"]
fb = [r for r in rows if r["event"] == "feedback"]
gnss = [r for r in rows if r["event"] == "gnss"]
cmds = [r for r in rows if r["event"] == "command"]
problems = []
def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok: problems.append(what)

check(len(states) > 100, f"{len(states)} TaskState samples")
# Sections switch: the valves' actual state changes at the field edges and the 0-rate buffer.
opens = sum(1 for a, b in zip(fb, fb[1:]) if b["fb_mask"] & ~a["fb_mask"])
closes = sum(1 for a, b in zip(fb, fb[1:]) if a["fb_mask"] & ~b["fb_mask"])
check(opens >= min_switches and closes >= min_switches, f"sections switched: {opens} openings, {closes} closings of the valves")
rates = sorted({c["rate_lpha"] for c in cmds if c["kind"] == "rate"})
check(bool(rates) and (expect_rate is None or expect_rate in rates), f"target rates sent: {rates}")
# The fix loss: the fault rises, the valves are shut within the hold distance.
loss = next((g for g in gnss if g["gnss"] == "holding" and g["reason"] in ("no_fix", "stale")), None)
check(loss is not None, "the fix loss raised the GNSS fault (holding)")
if loss:
    was_open = [f for f in fb if f["t"] <= loss["t"]]
    check(bool(was_open) and was_open[-1]["fb_mask"] != 0, "sections were open when the fix was lost")
    shut = next((f for f in fb if f["t"] > loss["t"] and f["fb_mask"] == 0), None)
    check(shut is not None, "sections closed after the fix loss")
    if shut:
        d = shut["odometer_m"] - loss["odometer_m"]
        # 0.3 m: the Telemetry decimation (100 Hz) and the fix period's odometer step (10 Hz x 2.8 m/s).
        check(d <= hold + 0.3, f"valves shut {d:.2f} m after the loss (hold distance {hold} m)")
    closed = next((g for g in gnss if g["t"] > loss["t"] and g["gnss"] == "closed"), None)
    check(closed is not None, "the fault went on to 'closed' while the fix stayed lost")
    fault_states = [s for s in states if s["t"] > loss["t"] and s["gnss"] in ("holding", "closed")]
    check(bool(fault_states) and fault_states[-1]["faults"] >= 1, "TaskState shows the fault")
    back = next((g for g in gnss if g["t"] > loss["t"] and g["gnss"] in ("ok", "warning")), None)
    check(back is not None, "the restored fix ended the fault")
    if back:
        resumed = next((f for f in fb if f["t"] > back["t"] and f["fb_mask"] != 0), None)
        check(resumed is not None, "sections resumed after the restored fix")
warn = next((g for g in gnss if g["gnss"] == "warning"), None)
check(warn is not None and warn["reason"] in ("quality_degraded", "eph_high"),
      f"the RTK float fix warned ({warn['reason'] if warn else 'no warning'})")
# Time-tagged commands: spray-task sends SECTIONS_AT / TARGET_RATE_AT for T, the daemon's lead
# (Status) + the allowance before it; the daemon counts those that came too late for their T.
timed = [c for c in cmds if c.get("timed")]
check(bool(cmds) and len(timed) == (0 if plain else len(cmds)), f"{len(timed)} of {len(cmds)} commands sent time-tagged")
if plain: timed = cmds  # the fallback: the same figure against T
lead = max((s["daemon_section_lead_s"] for s in states if s.get("daemon_section_lead_s", -1) > 0), default=None)
check(lead is not None, f"the daemon's section lead from Status: {lead} s")
ahead = sorted(c["ahead_s"] for c in timed if c["kind"] == "sections")
if ahead:
    print(f"info: section commands sent {ahead[0]:.3f} .. {ahead[-1]:.3f} s before their T")
# Where the valves switched against T, from what spray-task saw: each section a time-tagged
# command changes, the first Telemetry feedback in the new state after it was sent; the travel
# (the daemon's odometer) between T and that feedback. Telemetry comes at 100 Hz (0.03 m at
# 2.8 m/s); the end-position feedback flips half the valves' travel after half travel (rig-a's
# simulated valves are instant). Not the position against the line: the live run has no truth.
def odo_at(t):
    for a, b in zip(states, states[1:]):
        if a["t"] <= t <= b["t"]:
            return a["odometer_m"] + (b["odometer_m"] - a["odometer_m"]) * (t - a["t"]) / (b["t"] - a["t"])
    return None
changes, prev = [], 0
for c in (c for c in timed if c["kind"] == "sections"):
    changes += [(c["at"], i, (c["mask"] >> i) & 1) for i in range(64) if ((c["mask"] ^ prev) >> i) & 1]
    prev = c["mask"]
# A section the planner switched again within 1 s (a boundary under the fixes' noise) cannot be
# told apart on the feedback: left out and counted.
offs, ambiguous = [], 0
for T, i, on in changes:
    if any(j == i and 0 < abs(U - T) < 1.0 for U, j, _ in changes):
        ambiguous += 1
        continue
    f = next((b for a, b in zip(fb, fb[1:]) if b["t"] > T - 1.0 and ((a["fb_mask"] >> i) & 1) != on
              and ((b["fb_mask"] >> i) & 1) == on), None)
    o = odo_at(T)
    if f is not None and o is not None: offs.append(f["odometer_m"] - o)
if offs:
    a = sorted(abs(x) for x in offs)
    q = lambda p: a[min(len(a) - 1, int(p * len(a)))]
    print(f"info: valve feedback against T (travel, m): {len(a)} switches ({ambiguous} left out: switched again "
          f"within 1 s), |offset| p50 {q(0.5):.3f}, p95 {q(0.95):.3f}, max {a[-1]:.3f}; signed mean "
          f"{sum(offs) / len(offs):+.3f} (+: after T)")
last = states[-1]
check(last["area_done_ha"] > 0.05, f"area done {last['area_done_ha']:.3f} of {last['area_total_ha']:.3f} ha, {last['volume_l']:.1f} L applied")
sys.exit(1 if problems else 0)
PY

# The record: from measured quantities only, so it is compared with the daemon's measured job
# totals (swept area) and the simulator's true volume.
/usr/bin/python3 - "$tmp/record.gpkg" "$tmp/report.json" <<'PY' || fail "as-applied record"
import json, sqlite3, sys
db = sqlite3.connect(sys.argv[1])
rep = json.load(open(sys.argv[2]))
problems = []
def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok: problems.append(what)
check(db.execute("PRAGMA integrity_check").fetchone()[0] == "ok", "record: PRAGMA integrity_check ok")
n, swept_m2, vol = db.execute("SELECT count(*), total(area_m2), total(volume_l) FROM as_applied").fetchone()
check(n > 0, f"record: {n} as-applied records")
rows = db.execute("SELECT record_json FROM job_record").fetchall()
check(len(rows) == 1, "record: the job record is present")
if rows and n > 0:
    jr = json.loads(rows[0][0])
    area_ha, vol_l = jr["treated_area_ha"], jr["volume_l"]
    job_ha, job_l, true_l = rep["job"]["area_ha"], rep["job"]["volume_l"], rep["control"]["applied_volume_l"]
    def pct(a, b): return (a - b) / b * 100.0 if b else float("inf")
    check(area_ha > 0, f"record: treated area {area_ha:.4f} ha (union), swept {swept_m2 / 1e4:.4f} ha, {vol_l:.2f} L")
    # The records' own swept areas follow the fixes' noise (20 cm eph in the demo), so only printed.
    print(f"info: record: swept area {pct(swept_m2 / 1e4, job_ha):+.2f} % from the daemon's {job_ha:.4f} ha")
    check(abs(pct(area_ha, job_ha)) <= 5, f"record: treated area {pct(area_ha, job_ha):+.2f} % from the daemon's swept {job_ha:.4f} ha")
    check(abs(pct(vol_l, true_l)) <= 5, f"record: volume {pct(vol_l, true_l):+.2f} % from the true {true_l:.2f} L (daemon measured {job_l:.2f} L)")
    check(all(k in jr for k in ("operator", "product", "crop", "start", "end", "faults")), "record: the job record's fields")
    codes = [f["code"] for f in jr["faults"]]
    check("gnss_holding" in codes and "gnss_closed" in codes, f"record: the fix loss is in the job record's faults: {codes}")
sys.exit(1 if problems else 0)
PY

# The daemon's side: the time-tagged commands it queued and how many came too late for their T.
[[ $plain = 1 ]] || /usr/bin/python3 - "$tmp/report.json" "$tmp/task.jsonl" <<'PY' || fail "time-tagged commands at the daemon"
import json, sys
rep = json.load(open(sys.argv[1]))
rows = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
sent = sum(1 for r in rows if r["event"] == "command" and r.get("timed"))
tc = rep.get("timed_commands", {})
problems = []
def check(ok, what):
    print(("ok:   " if ok else "FAIL: ") + what)
    if not ok: problems.append(what)
check(tc.get("received", 0) == sent, f"the daemon queued {tc.get('received', 0)} time-tagged commands of the {sent} sent")
# The fix loss's close is sent with its whole lead; a late one would be one the allowance missed.
# How many came too late depends on the DDS latency and the host's load: printed, and checked
# only to be the count Status published to spray-task.
late = tc.get("late", -1)
seen = max((r.get("daemon_timed_late", -1) for r in rows if r["event"] == "state"), default=-1)
check(late == seen, f"{late} came too late for their T, as Status told spray-task ({seen}); least time to spare "
      f"at receipt {tc.get('min_margin_s', float('nan')) * 1e3:.1f} ms")
sys.exit(1 if problems else 0)
PY
echo "PASS"
