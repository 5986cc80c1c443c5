#!/bin/sh
# The supervisor's fault table on a bus: spray-rigd (SocketCAN, its real-time loop, DDS on
# loopback) against spray-rig-sim on vcan0, as on the vehicle, with every fault coming from
# outside the daemon: spray-rig-sim --fault (its devices misbehave), cangen floods, cansend error
# frames, the link taken down, SIGKILL and SIGTERM. candump -L records the bus, spray-telemetry
# --csv the DDS telemetry; hil_faults_check turns both into one row per case (tests/hil/README.md).
#   sh hil_faults.sh          (runs in the payload dir: the VM's /payload or a temp copy)
# Every injection is dated on the bus: spray-rig-sim sends 0x7F0 [kind+1, on/off] when it
# switches a fault, this script sends 0x7F1 [case, on/off] before its own. The daemon is run as
# systemd runs spray-rigd.service (Restart=on-failure, RestartSec=1s): a crash restarts it with
# resume.toml, a clean exit (SIGTERM) leaves it down.
# Env: HIL_CAN (vcan0), HIL_OUT (a temp dir), HIL_RATE_HZ (both loops; default the config's 1000),
#      HIL_ALLOWANCE_MS (sanity bound = 2 x deadline + this; the checker's default 500 ms).
set -u
cd "$(dirname "$0")"
# The injector outranks the loops (util-linux chrt in the payload; busybox has none): in an
# emulated guest the two SCHED_FIFO loops, catching up, starve everything below them, and the
# timeline and its markers would drift by seconds. What it starts runs as SCHED_OTHER again.
if [ -x ./chrt ] && [ -z "${HIL_FAULTS_RT:-}" ]; then
  HIL_FAULTS_RT=1 exec ./chrt -f 85 sh "$0" "$@"
fi
OTHER=""  # a prefix, not a function: "$!" must be the process itself, not a subshell
[ -x ./chrt ] && OTHER="./chrt -o 0"
can=${HIL_CAN:-vcan0}
out=${HIL_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/hil-faults.XXXXXX")}
mkdir -p "$out"
: > "$out/events.log"
rate_hz=${HIL_RATE_HZ:-1000}
rate="--set loop.rate_hz=$rate_hz"
# The pressure deadlines are five periods (5 ms at 1 kHz), as hil.sh keeps them at 250 Hz.
stale_ms=$(( 5000 / rate_hz ))
[ "$stale_ms" -ge 5 ] || stale_ms=5
daemon_set="$rate --set supervisor.pressure_stale_ms=$stale_ms --set supervisor.pressure_invalid_ms=$stale_ms
  --set can.status.period_ms=10 --set dds.enabled=true --set dds.interface=lo
  --set supervisor.overrun_streak_limit=100 --set dds.commands_enabled=true"
# overrun_streak (10 late cycles: Safe, latched) is a row about the host's timing, tested
# in-process (tests/supervisor_faults) and on the host (tests/realtime). The emulated VM stalls
# for up to 85 ms (platform.md), which would latch Safe and hide every bus row after it.
export CYCLONEDDS_URI="<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"

up() { cut -d' ' -f1 /proc/uptime; }  # busybox date has no %N; 10 ms resolution is enough here
say() { echo "hil-faults: t=$(awk -v a="${t0:-0}" -v n="$(up)" 'BEGIN { printf "%.2f", n - a }')s $*"; }
after() {  # sleep until SECONDS on the scenario clock (t0: when the rig heard the daemon)
  awk -v s="$1" -v a="$t0" -v n="$(up)" 'BEGIN { d = a + s - n; if (d > 0) system("sleep " d) }'
}
mark() { cansend "$can" "$(printf '7F1#%02X%02X' "$1" "$2")" 2>/dev/null; }
event() { echo "$* uptime=$(up)" >> "$out/events.log"; }

# A large receive buffer and a higher share of the CPU: the recorder must not lose frames to the
# two real-time loops (-d reports drops in the log, the checker counts them).
# On "any" (every CAN interface): a socket bound to vcan0 itself gets ENETDOWN before the frames
# still queued when the link goes down, and candump exits; restarted (appending) all the same.
record() {
  while [ ! -f "$out/stop-recording" ]; do
    if [ -x ./chrt ]; then ./chrt -f 70 candump -L -d -r 16777216 any; else candump -L -d -r 16777216 any; fi
    sleep 0.01
  done >> "$out/candump.log" 2>>"$out/candump.err"
}
: > "$out/candump.log"
record &
dump=$!
$OTHER ./spray-telemetry --csv "$out/telemetry.csv" --stats > "$out/telemetry.log" 2>&1 &
telem=$!

# Device faults of the rig, on the scenario clock (faults.toml for the operating point).
$OTHER ./spray-rig-sim --config ./rig-a.toml $rate --can "$can" --scenario ./faults.toml \
  --wait-for-daemon 20 --duration 120 --report "$out/sim.json" \
  --fault pressure_silent@3:0.3 --fault pressure_nan@5:0.3 --fault pressure_range@7:0.3 \
  --fault pressure_dlc@9:0.3 --fault speed_silent@11:1.6 --fault speed_not_available@15:0.6 \
  --fault speed_error@17:0.6 --fault speed_wrong_source@19:0.6 \
  --fault valve_heartbeat_lost@25:0.8 --fault section_mismatch@27:2.5 \
  --fault valve_stuck@37:6.5 > "$out/sim.log" 2>&1 &
rig=$!
sleep 0.3

# systemd's part: Restart=on-failure, RestartSec=1s (systemd/spray-rigd.service).
supervise() {
  n=0
  scenario=./faults.toml
  duration=200  # ended by SIGKILL, then SIGTERM: a starved VM must not end it first
  while :; do
    n=$((n + 1))
    # shellcheck disable=SC2086 # $daemon_set is a list of words
    $OTHER ./spray-rigd --config ./rig-a.toml $daemon_set --can "$can" --time real --scenario "$scenario" \
      --duration "$duration" --report "$out/daemon$n.json" --status-period 0 \
      > "$out/daemon$n.log" 2>&1 &
    echo $! > "$out/daemon.pid"
    event "daemon_start n=$n pid=$!"
    wait $!
    rc=$?
    event "daemon_exit n=$n rc=$rc"
    # systemd counts exit 0 and death by SIGHUP/SIGINT/SIGTERM/SIGPIPE as clean: no restart.
    case $rc in 0|129|130|141|143) break ;; esac
    [ "$n" -ge 2 ] && break
    sleep 1
    scenario=./resume.toml
    duration=200
  done
}
supervise &
sup=$!

i=0
until grep -q "daemon heard" "$out/sim.log" 2>/dev/null; do
  i=$((i + 1))
  [ $i -le 200 ] && kill -0 "$rig" 2>/dev/null || { echo "hil-faults: the rig never heard the daemon"; cat "$out/sim.log" "$out"/daemon*.log; exit 1; }
  sleep 0.1
done
t0=$(up)
say "rig, daemon (loops at $rate_hz Hz, DDS on lo), candump and spray-telemetry running on $can"

# The operator clears the latched rows: spraying off, then on, over DDS (in the background: a
# participant takes a while to start in the VM; the pair keeps its order). Each answer (the Status
# that carries the command) is dated on the bus, 0x7F1 [7, 1] spray off, [7, 0] spray on ([8, 1]:
# the spray off about to be sent): the
# checker times a latched row's recovery against it, since in a loaded VM a command can take
# seconds to arrive. operator.log dates them on the scenario clock too.
operator_cycle() {
  ( mark 8 1; say "spray off sent" >> "$out/operator.log"
    $OTHER ./spray-telemetry --send spray off --timeout 10 >> "$out/operator.log" 2>&1
    mark 7 1; say "spray off answered" >> "$out/operator.log"
    sleep 0.3
    say "spray on sent" >> "$out/operator.log"
    $OTHER ./spray-telemetry --send spray on --timeout 10 >> "$out/operator.log" 2>&1
    mark 7 0; say "spray on answered" >> "$out/operator.log" ) &
}
# The cases the script injects itself meet a spraying rig: it waits (up to 10 s) until the daemon's
# latest RigStatus (0x18FF2080, ControllerState = the high nibble of byte 5) says spraying, so a
# row before them that is still latched, or an operator's command still on its way, is not
# blamed on them.
wait_spraying() {
  k=0 st=""
  while [ $k -lt 100 ]; do
    st=$(tail -n 3000 "$out/candump.log" | grep -a "18FF2080#" | tail -1 | sed 's/.*#//' | cut -c11)
    [ "$st" = 1 ] && return 0
    sleep 0.1; k=$((k + 1))
  done
  say "the daemon is not spraying after 10 s (ControllerState $st): injecting anyway"
}
after 29.8
operator_cycle; say "operator: spray off, on (DDS Command): clears section_mismatch"
after 44.3
operator_cycle; say "operator: spray off, on (DDS Command): clears valve_not_responding"

after 47
wait_spraying
# One canplayer for the burst, its marker first: 50 stuff errors, the controller's RX passive.
{ echo "(0.000000) $can 7F1#0301"; k=0
  while [ $k -lt 50 ]; do echo "(0.000000) $can 20000088#0000040000000000"; k=$((k + 1)); done
  echo "(0.000000) $can 20000004#0010000000000000"; } > "$out/burst.log"
canplayer -t -I "$out/burst.log"
sleep 0.5
cansend "$can" 20000004#0040000000000000   # controller: back to error active
mark 3 0
say "error-frame burst: 50 stuff errors, RX passive for 0.5 s, active again"

sleep 2.5  # its alarm clears bus_clear (1 s) after the burst: the next case comes after that
if [ "$(id -u)" = 0 ]; then
  wait_spraying
  mark 4 1; ip link set dev "$can" down; say "$can down"
  sleep 0.5
  ip link set dev "$can" up; mark 4 0; say "$can up"
  sleep 1
  operator_cycle; say "operator: spray off, on (DDS Command): clears can_bus_off"
else
  say "not root: $can down/up skipped"
fi

after 56
wait_spraying
mark 5 1; kill -KILL "$(cat "$out/daemon.pid")"; event "sigkill"; say "SIGKILL spray-rigd"
# The floods and SIGTERM meet the restarted daemon once it sprays again: its report (written at
# SIGTERM) holds the counters the flood rows need.
k=0
until grep -q -- "-> spraying" "$out/daemon2.log" 2>/dev/null || [ $k -ge 300 ]; do sleep 0.1; k=$((k + 1)); done
say "restarted spray-rigd sprays again"
sleep 1
mark 1 1; $OTHER cangen "$can" -g 0 -i -n 5000 -I 710 -L 8 -D r; mark 1 0
say "flood of 5000 frames on 0x710 (the transducer heartbeat: in the daemon's filters)"
sleep 1
mark 2 1; $OTHER cangen "$can" -g 0 -i -n 5000 -I 123 -L 8 -D r; mark 2 0
say "flood of 5000 frames on 0x123 (not in the daemon's filters)"

sleep 1.5
mark 6 1; kill -TERM "$(cat "$out/daemon.pid")"; event "sigterm"; say "SIGTERM spray-rigd"
wait "$sup"
say "daemon down: $(tail -1 "$out/events.log")"
kill -TERM "$rig" 2>/dev/null
wait "$rig"; rig_rc=$?
sleep 1  # the subscriber takes the final Status
kill -INT "$telem" 2>/dev/null
k=0; while kill -0 "$telem" 2>/dev/null && [ $k -lt 50 ]; do sleep 0.1; k=$((k + 1)); done
kill -KILL "$telem" 2>/dev/null; wait "$telem" 2>/dev/null
touch "$out/stop-recording"
kill $(pidof candump) 2>/dev/null
wait "$dump" 2>/dev/null
say "recorders stopped; checking"
say "rig exit $rig_rc; $(grep -c . "$out/events.log") events"
cat "$out/events.log"
echo "--- spray-rig-sim"; cat "$out/sim.log"
for f in "$out"/daemon*.log; do echo "--- $f (supervisor events)"; grep -E "supervisor|fault|state|exit" "$f" | tail -60; done
echo "--- spray-telemetry"; tail -5 "$out/telemetry.log"
echo "--- operator commands"; cat "$out/operator.log" 2>/dev/null
rc=0
[ "$rig_rc" = 0 ] || { echo "hil-faults: spray-rig-sim exited $rig_rc"; rc=1; }
./hil_faults_check --dir "$out" --dbc ./rig-a.dbc --loop-rate-hz "$rate_hz" \
  --pressure-deadline-ms "$stale_ms" ${HIL_ALLOWANCE_MS:+--allowance-ms $HIL_ALLOWANCE_MS} \
  --json "$out/hil-faults.json" --markdown "$out/hil-faults.md" || rc=1
# The host keeps the results: the console is all that leaves the VM.
echo "HIL-FAULTS-JSON-BEGIN"; cat "$out/hil-faults.json" 2>/dev/null; echo "HIL-FAULTS-JSON-END"
echo "HIL-FAULTS-MD-BEGIN"; cat "$out/hil-faults.md" 2>/dev/null; echo "HIL-FAULTS-MD-END"
say "done, rc $rc (files in $out)"
exit $rc
