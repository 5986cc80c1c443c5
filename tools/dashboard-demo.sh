#!/usr/bin/env bash
# One command: spray-rigd on the simulated Rig A (the 40-s field pass on repeat, real time, DDS on
# loopback, commands enabled) and spray-dashboard, then the URL. Ctrl-C stops both.
#   tools/dashboard-demo.sh [--port 8080] [--steady]
# --steady: no scenario, one long run at the config's default speed (the daemon never restarts).
# Commands need the token printed below (the page asks for it); the daemon range-checks each.
set -euo pipefail
cd "$(dirname "$0")/.."
port=8080 steady=0
while [[ $# -gt 0 ]]; do
  case $1 in
    --port) port=$2; shift 2 ;;
    --steady) steady=1; shift ;;
    *) echo "usage: $0 [--port N] [--steady]"; exit 2 ;;
  esac
done
BUILD=${BUILD_DIR:-build}
if [[ ! -x $BUILD/daemon/spray-rigd || ! -x $BUILD/tools/spray_dashboard/spray-dashboard ]]; then
  bash tools/install-deps.sh
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build "$BUILD" -j "$(nproc)" --target spray-rigd spray-dashboard
fi
export CYCLONEDDS_URI="<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>"
domain=42
mkdir -p out
token_file=out/dashboard.token
if [[ ! -s $token_file ]]; then
  (umask 077; head -c 18 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$token_file")
fi
chmod 600 "$token_file"

daemon_args=(--config config/rig-a.toml --sim --time real --quiet
             --set dds.enabled=true --set dds.commands_enabled=true --set dds.domain=$domain)
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null; echo; echo "dashboard-demo: stopped"' EXIT
trap 'exit 0' INT TERM
if [[ $steady == 1 ]]; then
  "$BUILD/daemon/spray-rigd" "${daemon_args[@]}" --duration 86400 >out/dashboard-demo-daemon.log 2>&1 &
else
  # The field pass is 40 s; each pass is a new daemon run (the page shows the restart as a
  # moment of "stale", then goes on).
  (child=0
   trap 'kill $child 2>/dev/null; exit 0' TERM
   while true; do
     "$BUILD/daemon/spray-rigd" "${daemon_args[@]}" --scenario config/scenarios/field-pass.toml &
     child=$!
     wait $child || true
   done) >out/dashboard-demo-daemon.log 2>&1 &
fi
pids+=($!)
"$BUILD/tools/spray_dashboard/spray-dashboard" --listen 127.0.0.1:$port --domain $domain \
  --commands-enabled --token-file "$token_file" &
pids+=($!)
sleep 1
echo
echo "  Open  http://127.0.0.1:$port/"
echo "  Token $(cat "$token_file")   (for commands; also in $token_file)"
echo "  Daemon log: out/dashboard-demo-daemon.log. Ctrl-C stops both."
echo
wait
