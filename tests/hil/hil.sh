#!/bin/sh
# Hardware-in-the-loop on vcan: spray-rigd (SocketCAN, real time) against spray-rig-sim (the
# simulated Rig A) as two processes, the way they run on a bench. Runs in the payload dir (in the
# qemu VM of tools/vcan_vm, or on a host with vcan0; see tools/vcan_vm/README.md).
#   sh hil.sh [SCENARIO.toml [DURATION_S]]        (default: field-pass-short.toml, 12 s)
# Phases, from the moment the rig hears the daemon (the rig starts first and holds its scenario
# clock until then, --wait-for-daemon, so both play the scenario from the same instant):
#   0 .. D       the scenario; at 4 s cansend injects 5 wheel-speed frames from a wrong source
#                address (SA 0x42, the daemon accepts only the tractor's 0xF0) and 4 error frames
#   D+0.5 .. +1  vcan0 down, then up, with both running (needs root: skipped otherwise)
#   D+2.5, D+3   the daemon, then the rig stop; hil_check asserts on their reports, the daemon's
#                log and the candump -L capture.
# Env: HIL_CAN (vcan0), HIL_OUT (a temp dir), HIL_DOSE_TOLERANCE (3 %), HIL_RATE_HZ (the loop
# rate of both, loop.rate_hz; default the config's 1000. ctest uses 250 in the VM: see CMakeLists),
# HIL_STRICT=1 (judge the dose error even when the loops did not keep time: see hil_check).
set -u
cd "$(dirname "$0")"
scenario=${1:-./field-pass-short.toml}
dur=${2:-12}
can=${HIL_CAN:-vcan0}
rate=${HIL_RATE_HZ:+--set loop.rate_hz=$HIL_RATE_HZ}
# The supervisor's pressure deadlines are "5 missed periods" (5 ms at 1 kHz): keep them 5 periods
# at a slower loop, as an integrator configuring a 250 Hz rig would.
daemon_rate=$rate
if [ -n "${HIL_RATE_HZ:-}" ]; then
  stale_ms=$(( 5000 / HIL_RATE_HZ ))
  daemon_rate="$rate --set supervisor.pressure_stale_ms=$stale_ms --set supervisor.pressure_invalid_ms=$stale_ms"
fi
out=${HIL_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/hil.XXXXXX")}
mkdir -p "$out"
name=$(sed -n 's/^name *= *"\(.*\)"/\1/p' "$scenario" | head -1)
t0=$(date +%s)
say() { echo "hil: t=$(( $(date +%s) - t0 ))s $*"; }
after() {  # after SECONDS: sleep until that many seconds into the scenario
  awk -v s="$1" -v a="$rig_start" -v n="$(date +%s.%N 2>/dev/null || date +%s)" \
    'BEGIN { d = a + s - n; if (d > 0) system("sleep " d) }'
}

candump -L "$can" > "$out/candump.log" 2>"$out/candump.err" &
dump=$!
# shellcheck disable=SC2086 # $rate is empty or two words
./spray-rig-sim --config ./rig-a.toml $rate --can "$can" --scenario "$scenario" --wait-for-daemon 20 \
  --duration "$(awk -v d="$dur" 'BEGIN { print d + 3.0 }')" --report "$out/sim.json" \
  > "$out/sim.log" 2>&1 &
rig=$!
sleep 0.3
./spray-rigd --config ./rig-a.toml $daemon_rate --can "$can" --time real --scenario "$scenario" \
  --duration "$(awk -v d="$dur" 'BEGIN { print d + 2.5 }')" --report "$out/daemon.json" \
  --status-period 0 > "$out/daemon.log" 2>&1 &
daemon=$!
i=0
until grep -q "daemon heard" "$out/sim.log" 2>/dev/null; do
  i=$((i + 1))
  [ $i -le 200 ] && kill -0 "$rig" 2>/dev/null || { echo "hil: the rig never heard the daemon"; cat "$out/sim.log" "$out/daemon.log"; exit 1; }
  sleep 0.1
done
rig_start=$(date +%s.%N 2>/dev/null || date +%s)
say "rig (pid $rig) and daemon (pid $daemon) on $can, scenario $name, $dur s${HIL_RATE_HZ:+, loops at $HIL_RATE_HZ Hz}"

after 4
rejects=5 errors=0
for i in 1 2 3 4 5; do cansend "$can" 0CFE4842#E803FFFFFFFF01FF; done  # PGN 65096 from SA 0x42
# Error frames as a controller reports them (CAN_ERR_FLAG 0x20000000 | class): a stuff error,
# RX warning, back to error-active, and a lost arbitration.
for f in 20000088#0000040000000000 20000004#0004000000000000 \
         20000004#0040000000000000 20000002#0500000000000000; do
  cansend "$can" "$f" && errors=$((errors + 1))
done
say "injected $rejects wrong-source speed frames and $errors error frames"

link=""
if [ "$(id -u)" = 0 ]; then
  after "$(awk -v d="$dur" 'BEGIN { print d + 0.5 }')"
  ip link set dev "$can" down && say "$can down"
  sleep 0.5
  ip link set dev "$can" up && say "$can up"
  link=--link-cycle
else
  say "not root: interface down/up skipped"
fi

wait "$daemon"; daemon_rc=$?
wait "$rig"; rig_rc=$?
kill "$dump" 2>/dev/null; wait "$dump" 2>/dev/null
say "daemon exit $daemon_rc, rig exit $rig_rc"
echo "--- spray-rig-sim"; cat "$out/sim.log"
echo "--- spray-rigd (supervisor events, summary)"; grep -v "^ *$" "$out/daemon.log" | tail -40
echo "---"
rc=0
[ "$daemon_rc" = 0 ] || { echo "hil: spray-rigd exited $daemon_rc"; rc=1; }
[ "$rig_rc" = 0 ] || { echo "hil: spray-rig-sim exited $rig_rc"; rc=1; }
./hil_check --dir "$out" --dbc ./rig-a.dbc --scenario "$name" --scenario-duration "$dur" \
  --dose-tolerance "${HIL_DOSE_TOLERANCE:-3}" --loop-rate-hz "${HIL_RATE_HZ:-1000}" \
  --injected-rejects "$rejects" \
  --injected-errors "$errors" $link ${HIL_STRICT:+--strict} || rc=1
say "done, rc $rc (files in $out)"
exit $rc
