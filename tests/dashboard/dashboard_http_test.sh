#!/usr/bin/env bash
# HTTP-level checks of spray-dashboard with curl, against spray-rigd --sim --time real over DDS on
# loopback: /api/status is JSON, the SSE stream delivers samples continuously at about the
# configured rate, POST /api/command is 403 with commands disabled and 401 without (or with a
# wrong) token when enabled, and a token file others can read is refused at start.
#   dashboard_http_test.sh --daemon BIN --dashboard BIN --config TOML --scenario TOML
set -euo pipefail
while [[ $# -gt 0 ]]; do
  case $1 in
    --daemon) daemon=$2; shift 2 ;;
    --dashboard) dashboard=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --scenario) scenario=$2; shift 2 ;;
    *) echo "unknown argument $1"; exit 2 ;;
  esac
done
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

domain=$((200 + $$ % 30))   # tests/dds uses 0 and 100-199
"$daemon" --config "$config" --sim --time real --scenario "$scenario" --duration 60 --quiet \
  --set dds.enabled=true --set dds.commands_enabled=true --set dds.domain=$domain \
  >"$tmp/daemon.log" 2>&1 &
pids+=($!)

port=$(free_port)
"$dashboard" --listen 127.0.0.1:$port --domain $domain --stream-hz 50 >"$tmp/dash.log" 2>&1 &
pids+=($!)
url=http://127.0.0.1:$port

# /api/status: 200 with the daemon's Status as JSON once discovery is done.
for _ in $(seq 50); do
  code=$(curl -s -o "$tmp/status.json" -w '%{http_code}' "$url/api/status" || true)
  [[ $code == 200 ]] && break
  sleep 0.2
done
[[ $code == 200 ]] || fail "/api/status answered $code, expected 200"
/usr/bin/python3 - "$tmp/status.json" <<'PY' || fail "/api/status is not the expected JSON"
import json, sys
s = json.load(open(sys.argv[1]))
for k in ("rig_id", "state", "operating_point", "last_command", "faults", "loop", "dashboard"):
    assert k in s, f"no '{k}'"
assert s["loop"]["cycles"] > 0, "no loop cycles"
assert s["dashboard"]["commands_enabled"] is False
print(f"ok: /api/status JSON: rig {s['rig_id']} {s['state']}, target {s['operating_point']['target_rate_lpha']} L/ha")
PY
ctype=$(curl -s -o /dev/null -w '%{content_type}' "$url/api/status")
[[ $ctype == application/json* ]] || fail "/api/status content type $ctype"

# The stream: 4 s of SSE; samples keep coming (no second without one) at about 50 Hz.
curl -s -N --max-time 4 "$url/api/telemetry" >"$tmp/sse.txt" || true
/usr/bin/python3 - "$tmp/sse.txt" <<'PY' || fail "the telemetry stream is not continuous"
import json, sys
events, ev = [], None
for line in open(sys.argv[1]):
    line = line.rstrip("\n")
    if line.startswith("event: "): ev = line[7:]
    elif line.startswith("data: ") and ev == "telemetry": events.append(json.loads(line[6:]))
ts = [e["t"] for e in events]
assert len(ts) >= 100, f"{len(ts)} telemetry events in 4 s, expected >= 100 (50 Hz)"
span = ts[-1] - ts[0]
rate = (len(ts) - 1) / span
gap = max(b - a for a, b in zip(ts, ts[1:]))
assert 40 <= rate <= 60, f"stream rate {rate:.1f} Hz (sample time), expected 50 +- 10"
assert gap < 1.0, f"largest gap between samples {gap:.3f} s"
assert all(b > a for a, b in zip(ts, ts[1:])), "sample times not increasing"
for k in ("p", "p_set", "v", "rate", "rate_target", "u", "sections", "state"):
    assert k in events[-1], f"frame has no '{k}'"
print(f"ok: SSE {len(ts)} samples over {span:.2f} s of loop time: {rate:.1f} Hz, largest gap {gap*1000:.0f} ms")
PY
grep -q '^event: status' "$tmp/sse.txt" || fail "the stream carried no status event"

# Commands disabled: 403 whatever the token.
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
       -d '{"target_rate_lpha":250}' "$url/api/command")
[[ $code == 403 ]] || fail "POST /api/command with commands disabled: $code, expected 403"
echo "ok: commands disabled: 403 $(cat "$tmp/r.json")"

# A second dashboard on the same port: refused, not sharing the port.
if timeout 10 "$dashboard" --listen 127.0.0.1:$port --domain $domain >"$tmp/second.log" 2>&1; then
  fail "a second dashboard started on port $port"
fi
grep -q "cannot bind" "$tmp/second.log" || fail "second dashboard on the same port: $(cat "$tmp/second.log")"
echo "ok: port in use: $(cat "$tmp/second.log")"

# A token file others can read: refused at start, with the reason.
printf 'http-test-token-0123456789\n' >"$tmp/token"
chmod 644 "$tmp/token"
if "$dashboard" --listen 127.0.0.1:$(free_port) --domain $domain --commands-enabled \
     --token-file "$tmp/token" >"$tmp/refused.log" 2>&1; then
  fail "started with a world-readable token file"
fi
grep -q "lets group or other read it" "$tmp/refused.log" || fail "no clear reason: $(cat "$tmp/refused.log")"
echo "ok: world-readable token file refused: $(cat "$tmp/refused.log")"

# Commands enabled: 401 without and with a wrong token; with the token the daemon answers.
chmod 600 "$tmp/token"
port2=$(free_port)
"$dashboard" --listen 127.0.0.1:$port2 --domain $domain --commands-enabled --token-file "$tmp/token" \
  >"$tmp/dash2.log" 2>&1 &
pids+=($!)
url2=http://127.0.0.1:$port2
for _ in $(seq 50); do
  [[ $(curl -s -o /dev/null -w '%{http_code}' "$url2/api/status" || true) == 200 ]] && break
  sleep 0.2
done
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -d '{"target_rate_lpha":250}' "$url2/api/command")
[[ $code == 401 ]] || fail "POST without a token: $code, expected 401"
grep -q 'missing or wrong bearer token' "$tmp/r.json" || fail "401 body: $(cat "$tmp/r.json")"
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -H 'Authorization: Bearer wrong-token-000000000' \
       -d '{"target_rate_lpha":250}' "$url2/api/command")
[[ $code == 401 ]] || fail "POST with a wrong token: $code, expected 401"
echo "ok: no token / wrong token: 401"
auth="Authorization: Bearer http-test-token-0123456789"
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -H "$auth" -d '{"target_rate_lpha":"x"}' "$url2/api/command")
[[ $code == 400 ]] || fail "malformed body: $code, expected 400"
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -H "$auth" -d '{"target_rate_lpha":5000}' "$url2/api/command")
[[ $code == 422 ]] || fail "out-of-range rate: $code, expected 422 (rejected by the daemon): $(cat "$tmp/r.json")"
grep -q '5000' "$tmp/r.json" || fail "the daemon's reason does not name the value: $(cat "$tmp/r.json")"
echo "ok: out of range: 422 $(cat "$tmp/r.json")"
code=$(curl -s -o "$tmp/r.json" -w '%{http_code}' -X POST -H "$auth" -d '{"target_rate_lpha":250}' "$url2/api/command")
[[ $code == 200 ]] || fail "valid command: $code, expected 200: $(cat "$tmp/r.json")"
echo "ok: accepted: $(cat "$tmp/r.json")"
curl -s "$url2/api/status" | /usr/bin/python3 -c 'import json,sys; s=json.load(sys.stdin); assert s["operating_point"]["target_rate_lpha"] == 250, s["operating_point"]' \
  || fail "Status does not show the new target rate"
echo "ok: Status shows target 250 L/ha"
echo "dashboard.http: all checks passed"
