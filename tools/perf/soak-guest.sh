#!/bin/sh
# The guest half of tools/soak.sh: runs in the payload dir where vcan0 exists (the qemu VM of
# tools/vcan_vm, or a host with vcan). Everything the host needs comes back on stdout as
# "SOAK-..." lines, because the VM's files vanish at power-off.
#   sh soak-guest.sh SCENARIO DURATION_S RATE_HZ
# Order, so that the daemon's CAN counters can match candump frame for frame: candump first, then
# the daemon, then the rig, which sends nothing until it hears the daemon (--wait-for-daemon)
# and stops DURATION_S later, 1.5 s before the daemon: every rig frame reaches an open daemon
# socket. The daemon's faults after the rig has stopped (the inputs fall silent) are expected.
set -u
cd "$(dirname "$0")"
scenario=$1 dur=$2 rate=$3
can=${SOAK_CAN:-vcan0}
out=${SOAK_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/soak.XXXXXX")}
mkdir -p "$out"
sets="--set loop.rate_hz=$rate"
# The supervisor's pressure deadlines stay five loop periods (as tests/hil/hil.sh does).
stale_ms=$(( 5000 / rate ))
dsets="$sets --set supervisor.pressure_stale_ms=$stale_ms --set supervisor.pressure_invalid_ms=$stale_ms"

candump -L -d -r 8388608 "$can" > "$out/candump.log" 2>"$out/candump.err" &
dump=$!
sleep 0.3
# shellcheck disable=SC2086
./spray-rigd --config ./rig-a.toml $dsets --can "$can" --time real --scenario "$scenario" \
  --duration "$(awk -v d="$dur" 'BEGIN { print d + 1.5 }')" --report "$out/daemon.json" \
  --status-period 0 > "$out/daemon.log" 2>&1 &
daemon=$!
# shellcheck disable=SC2086
./spray-rig-sim --config ./rig-a.toml $sets --can "$can" --scenario "$scenario" --wait-for-daemon 20 \
  --duration "$dur" --report "$out/sim.json" > "$out/sim.log" 2>&1 &
rig=$!
echo "SOAK-START daemon=$daemon rig=$rig duration=$dur rate=$rate"
t0=$(date +%s)
rss() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null || echo -1; }
while kill -0 "$daemon" 2>/dev/null; do
  echo "SOAK-RSS $(( $(date +%s) - t0 )) $(rss "$daemon") $(rss "$rig")"
  i=0
  while [ $i -lt 10 ] && kill -0 "$daemon" 2>/dev/null; do sleep 1; i=$((i + 1)); done
done
wait "$daemon"; daemon_rc=$?
wait "$rig"; rig_rc=$?
sleep 0.3
kill "$dump" 2>/dev/null; wait "$dump" 2>/dev/null
echo "SOAK-EXIT daemon=$daemon_rc rig=$rig_rc"
# Per id: count, first and last timestamp (the log itself is too big for the serial console).
awk '/^\(/ { split($3, a, "#"); id = a[1]; t = substr($1, 2, length($1) - 2);
       n[id]++; if (!(id in f)) f[id] = t; l[id] = t }
     END { for (id in n) printf "SOAK-ID %s %d %s %s\n", id, n[id], f[id], l[id] }' "$out/candump.log"
# The inputs' silences on the bus, for the host to match the daemon's faults with: every gap
# between two frames of the transducer (0x190), the wheel speed (0CFE48F0) and the valve
# heartbeat (0x720) at least as long as the supervisor's limit for it (at most 500 lines), and
# the daemon's first valve command (its loop's t = 0).
awk -v ps="$stale_ms" '/^\(/ { split($3, a, "#"); id = a[1]; t = substr($1, 2, length($1) - 2) + 0;
       if (id == "220" && !have0) { have0 = 1; printf "SOAK-T0 %.6f\n", t }
       lim = -1
       if (id == "190") lim = ps; else if (id == "0CFE48F0") lim = 300; else if (id == "720") lim = 350
       if (lim < 0) next
       if ((id in last) && (t - last[id]) * 1000 >= lim && n < 500) {
         printf "SOAK-GAP %s %.6f %.1f\n", id, last[id], (t - last[id]) * 1000; n++ }
       last[id] = t }' "$out/candump.log"
# candump -d reports kernel-side drops on its socket as DROPCOUNT lines.
echo "SOAK-CANDUMP-ERR $(grep -a DROPCOUNT "$out/candump.log" | tail -1) $(tr '\n' ' ' < "$out/candump.err")"
echo "SOAK-DAEMON-JSON-BEGIN"; cat "$out/daemon.json"; echo "SOAK-DAEMON-JSON-END"
echo "SOAK-SIM-JSON-BEGIN"; cat "$out/sim.json"; echo "SOAK-SIM-JSON-END"
echo "SOAK-LOG-BEGIN"; grep -a "supervisor t=\|error\|warn" "$out/daemon.log" | tail -200; echo "SOAK-LOG-END"
echo "SOAK-SIMLOG-BEGIN"; tail -20 "$out/sim.log"; echo "SOAK-SIMLOG-END"
[ "$daemon_rc" = 0 ] && [ "$rig_rc" = 0 ]
