#!/bin/sh
# spray-tune on a bus (issue 9 item 7): spray-tune --can vcan0 against spray-rig-sim as the rig,
# two processes on vcan0 as on the vehicle (the qemu VM of tools/vcan_vm, or a host with vcan).
#   1. spray-tune --sim, then spray-tune --can vcan0 with the same settings: the dead zone, the
#      delays and the valve speed (the experiments that give c0, c1, h up/down and K_m);
#      tune_bus_check compares both with [sim.rig_a]'s truth (5 %).
#   2. spray-tune --can again; 3 s in, cangen puts pressure frames of 15 bar on the
#      transducer's id at 1 kHz (a lying transducer within its 16 bar span, between the rig's own
#      frames: the rig is "pushed" past supervisor.soft_limit_bar = 6.5): the tool must abort
#      with exit 4, reason over_pressure, and leave the valve
#      released (the last ValveCommand on the bus 0 V, enable off; candump -L records it).
# Env: TUNE_RATE_HZ (loop rate of both; default the config's 1000, ctest uses 250 in the VM as
# tests/hil does), TUNE_STALE_MS (can.pressure.stale_after_ms of the tool; default the config's
# 20 ms) and TUNE_HEARTBEAT_MS (supervisor.valve_heartbeat_timeout_ms, default 350 ms): ctest
# allows 300 and 1000 ms in the VM, where on a loaded host both processes stop for 100-400 ms
# at a time (the frame gaps are printed): an allowance for emulated timing, not for the rig;
# TUNE_OUT (a temp dir),
# TUNE_STRICT=1 (judge the identification even when the tool's loop did not keep time; see
# tune_bus_check.cpp).
set -u
cd "$(dirname "$0")"
can=${TUNE_CAN:-vcan0}
out=${TUNE_OUT:-$(mktemp -d "${TMPDIR:-/tmp}/tune-bus.XXXXXX")}
mkdir -p "$out"
sets=""
[ -n "${TUNE_RATE_HZ:-}" ] && sets="--set loop.rate_hz=$TUNE_RATE_HZ"
tool_sets="$sets"
[ -n "${TUNE_STALE_MS:-}" ] && tool_sets="$tool_sets --set can.pressure.stale_after_ms=$TUNE_STALE_MS"
[ -n "${TUNE_HEARTBEAT_MS:-}" ] && tool_sets="$tool_sets --set supervisor.valve_heartbeat_timeout_ms=$TUNE_HEARTBEAT_MS"
exps=deadzone,delay,gain
t0=$(date +%s)
say() { echo "tune_bus: t=$(( $(date +%s) - t0 ))s $*"; }

# shellcheck disable=SC2086
./spray-tune --config ./rig-a.toml $tool_sets --sim --experiments "$exps" --out "$out/sim.toml" \
  --report "$out/sim.json" > "$out/sim.log" 2>&1
say "spray-tune --sim exit $?"; grep identified "$out/sim.log"

rig() {  # start the rig; it holds its clock until it hears the tool
  # shellcheck disable=SC2086
  ./spray-rig-sim --config ./rig-a.toml $sets --can "$can" --wait-for-daemon 30 --quiet > "$out/rig-$1.log" 2>&1 &
  rig_pid=$!
  sleep 0.3
}

# The largest gap between frames of each of the rig's ids and the tool's valve command (a stall
# of either process in the emulated VM shows here), and the injected frames.
gaps() {
  awk '/^\(/ { split($3, a, "#"); id = a[1]; t = substr($1, 2, length($1) - 2) + 0;
         if (id in last && t - last[id] > gap[id]) gap[id] = t - last[id]; last[id] = t; n[id]++;
         if ($3 == "190#00007041") { inj++; if (!fi) fi = t; li = t } }
       END { for (id in n) printf "  %s: %d frames, largest gap %.0f ms\n", id, n[id], 1000 * gap[id];
             if (inj) printf "  injected 15 bar frames: %d over %.2f s\n", inj, li - fi }' "$1" | sort
}

rig identify
candump -L "$can" > "$out/identify.candump" 2>/dev/null &
dump=$!
# shellcheck disable=SC2086
./spray-tune --config ./rig-a.toml $tool_sets --can "$can" --experiments "$exps" --out "$out/bus.toml" \
  --report "$out/bus.json" > "$out/bus.log" 2>&1
bus_rc=$?
kill "$rig_pid" "$dump" 2>/dev/null; wait "$rig_pid" 2>/dev/null; wait "$dump" 2>/dev/null
say "spray-tune --can $can exit $bus_rc"; cat "$out/bus.log"; gaps "$out/identify.candump"

rig abort
candump -L "$can" > "$out/abort.candump" 2>/dev/null &
dump=$!
# shellcheck disable=SC2086
./spray-tune --config ./rig-a.toml $tool_sets --can "$can" --experiments "$exps" --out "$out/abort.toml" \
  --report "$out/abort.json" > "$out/abort.log" 2>&1 &
tool=$!
sleep 3
# REAL32 15.0 bar little-endian on PressureTransducerTPDO1 (0x190), 1 ms apart, until the tool
# has stopped (at most 20 s).
cangen "$can" -I 190 -L 4 -D 00007041 -g 1 -n 20000 &
inj=$!
say "injecting 15 bar pressure frames on 0x190"
wait "$tool"; abort_rc=$?
kill "$inj" 2>/dev/null; wait "$inj" 2>/dev/null
sleep 0.2
kill "$rig_pid" "$dump" 2>/dev/null; wait "$rig_pid" 2>/dev/null; wait "$dump" 2>/dev/null
say "spray-tune --can $can with the injection: exit $abort_rc"; cat "$out/abort.log"; gaps "$out/abort.candump"

./tune_bus_check --config ./rig-a.toml --dbc ./rig-a.dbc --sim-report "$out/sim.json" \
  --bus-report "$out/bus.json" --abort-report "$out/abort.json" --abort-candump "$out/abort.candump" \
  --abort-rc "$abort_rc" ${TUNE_STRICT:+--strict}
rc=$?
[ "$bus_rc" = 0 ] || echo "tune_bus: spray-tune --can exited $bus_rc (judged above)"
say "done, rc $rc"
exit $rc
