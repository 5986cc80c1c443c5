#!/usr/bin/env bash
# spray-dashboard's cost: CPU (% of one core) and max RSS while it streams at 50 Hz to one
# headless browser (Debian's chromium, through the browser test's --hold mode) for ~20 s, fed by
# spray-rigd --sim --time real over DDS on loopback. Prints the figures and writes
# out/dashboard-figures.json {"cpu_pct", "max_rss_kib", "stream_hz", "command", "date", "machine"}
# (PERFORMANCE.md reads it).
# Targets: <= 5 % of a core, <= 40 MB RSS.
#   tools/bench/dashboard_figures.sh [SECONDS]     (BUILD_DIR=build by default)
set -euo pipefail
cd "$(dirname "$0")/../.."
hold=${1:-20}
BUILD=${BUILD_DIR:-build}
daemon=$BUILD/daemon/spray-rigd
dashboard=$BUILD/tools/spray_dashboard/spray-dashboard
npm_dir=$BUILD/tests/dashboard/npm
for f in "$daemon" "$dashboard" "$npm_dir/node_modules/playwright-core/package.json"; do
  [[ -e $f ]] || { echo "dashboard_figures: $f missing (build spray-rigd, spray-dashboard and spray_dashboard_test_npm)"; exit 1; }
done
export CYCLONEDDS_URI="<General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address='127.0.0.1'/></Peers></Discovery>"
domain=$((200 + $$ % 30))
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
tmp=$(mktemp -d)
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$tmp"' EXIT

"$daemon" --config config/rig-a.toml --sim --time real --duration $((hold + 30)) --quiet \
  --set dds.enabled=true --set dds.domain=$domain >"$tmp/daemon.log" 2>&1 &
pids+=($!)
"$dashboard" --listen 127.0.0.1:$port --domain $domain --stream-hz 50 >"$tmp/dash.log" 2>&1 &
dash=$!
pids+=($dash)
for _ in $(seq 50); do
  [[ $(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/api/status" || true) == 200 ]] && break
  sleep 0.2
done

ticks() { awk '{ print $14 + $15 }' "/proc/$dash/stat"; }  # utime + stime, clock ticks
hz=$(getconf CLK_TCK)
# The browser-side helper: waits for the first frame, prints HOLD_START, holds the page `hold` s.
node tests/dashboard/dashboard_browser_test.mjs --daemon "$daemon" --dashboard "$dashboard" \
  --config config/rig-a.toml --scenario config/scenarios/field-pass.toml --npm-dir "$npm_dir" \
  --attach "http://127.0.0.1:$port/" --hold "$hold" >"$tmp/browser.log" 2>&1 &
browser=$!
pids+=($browser)
for _ in $(seq 300); do grep -q HOLD_START "$tmp/browser.log" && break; sleep 0.1; done
grep -q HOLD_START "$tmp/browser.log" || { cat "$tmp/browser.log"; echo "dashboard_figures: the browser never got a frame"; exit 1; }
t0=$(date +%s.%N); c0=$(ticks)
wait $browser || { cat "$tmp/browser.log"; exit 1; }
t1=$(date +%s.%N); c1=$(ticks)
rss=$(awk '/^VmHWM:/ { print $2 }' "/proc/$dash/status")
line=$(grep HOLD_END "$tmp/browser.log")
stream_hz=$(sed -n 's/.* hz=\([0-9.]*\).*/\1/p' <<<"$line")
cpu=$(awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$hz" \
      'BEGIN { printf "%.2f", (c1 - c0) / hz / (t1 - t0) * 100 }')
echo "dashboard_figures: ${line#HOLD_END }"
echo "dashboard_figures: spray-dashboard CPU ${cpu} % of a core over $(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}') s (target <= 5 %), max RSS ${rss} KiB (target <= 40960 KiB), stream ${stream_hz} Hz to one browser"
mkdir -p out
printf '{"cpu_pct": %s, "max_rss_kib": %s, "stream_hz": %s, "command": "bash tools/bench/dashboard_figures.sh %s", "date": "%s", "machine": "%s"}\n' \
  "$cpu" "$rss" "$stream_hz" "$hold" "$(date -u +%FT%TZ)" "$(uname -n) $(uname -r), $(nproc) CPUs" >out/dashboard-figures.json
cat out/dashboard-figures.json
