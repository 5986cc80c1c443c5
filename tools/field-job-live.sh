#!/usr/bin/env bash
# The field job in real time (tools/field-job.sh --real-time runs this): spray-rigd --sim --time
# real drives the job's route speed profile; spray-nmea writes the GNSS receiver's NMEA along the
# same route, which gpsfake replays into gpsd; spray-task plans and switches the sections over DDS;
# spray-dashboard shows the map. Ctrl-C stops everything. Logs and spray-task's JSON lines in --out.
#   tools/field-job-live.sh [--job FILE] [--config RIG.toml] [--build DIR] [--port 8080]
#                           [--lose T:DUR]... [--degrade T:DUR:QUALITY[:SIGMA]]... [--out DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
job=$root/config/fields/demo/job.toml
config=$root/config/rig-a.toml
build=$root/build
port=8080
out=$root/out/field-job-live
nmea_args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --real-time) shift ;;
    --job) job=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --lose|--degrade) nmea_args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n 2,7p "$0"; exit 0 ;;
    *) echo "field-job-live: unknown argument $1" >&2; exit 2 ;;
  esac
done
for b in daemon/spray-rigd tools/spray_task/spray-task tools/spray_nmea/spray-nmea tools/spray_dashboard/spray-dashboard; do
  [[ -x $build/$b ]] || { echo "field-job-live: $build/$b missing (cmake --build $build)" >&2; exit 1; }
done
command -v gpsfake >/dev/null || { echo "field-job-live: gpsfake missing (tools/install-deps.sh)" >&2; exit 1; }
PATH=$PATH:/usr/sbin
mkdir -p "$out"
: "${CYCLONEDDS_URI:=<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>}"
export CYCLONEDDS_URI
pids=()
cleanup() { for p in "${pids[@]}"; do kill -- "-$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT INT TERM

"$build/tools/spray_nmea/spray-nmea" --job "$job" --out "$out/route.nmea" --scenario "$out/route-scenario.toml" \
  --lead-in 8 "${nmea_args[@]}"
# The daemon's boom is the job's: nozzles per section from [boom], the pump grown with the nozzles
# as tools/bench/scaling.sh does (40 L/min per 12 nozzles).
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
domain=$((150 + $$ % 40))
gport=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')

setsid "$build/tools/spray_dashboard/spray-dashboard" --listen 127.0.0.1:$port --domain $domain --job "$job" \
  --sections "$(/usr/bin/python3 -c "import sys,tomllib; print(min(32, len(tomllib.load(open(sys.argv[1],'rb'))['boom']['section_widths_m'])))" "$job")" \
  >"$out/dashboard.log" 2>&1 &
pids+=($!)
setsid "$build/tools/spray_task/spray-task" --job "$job" --gpsd 127.0.0.1:$gport --domain $domain \
  --log "$out/task.jsonl" >"$out/task.log" 2>&1 &
pids+=($!)
setsid gpsfake -q -1 -c 0.025 -P "$gport" "$out/route.nmea" >"$out/gpsfake.log" 2>&1 &
pids+=($!)
echo "field-job-live: dashboard http://127.0.0.1:$port/ (DDS domain $domain, gpsd :$gport); logs in $out"
"$build/daemon/spray-rigd" --config "$config" --sim --time real --scenario "$out/route-scenario.toml" --quiet \
  "${sets[@]}" --set dds.enabled=true --set dds.commands_enabled=true --set dds.domain=$domain \
  --report "$out/field-job-live.json" | tee "$out/daemon.log"
tail -1 "$out/task.jsonl" 2>/dev/null || true
