#!/usr/bin/env bash
# Runs the spray-tune-on-a-bus test (tests/tune_bus, qemu VM or host vcan) and keeps its figures
# as out/tune-bus.json for PERFORMANCE.md:  bash tools/perf/tune-bus-figures.sh [--build build]
# With --from-log FILE it only extracts them from an earlier `ctest -R tune_bus -V` output.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$root/build log=""
while [ $# -gt 0 ]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --from-log) log=$2; shift 2 ;;
    *) echo "tune-bus-figures.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$root/out"
if [ -z "$log" ]; then
  log=$root/out/tune-bus-ctest.log
  ctest --test-dir "$build" -R tune_bus -V > "$log" 2>&1 || true
fi
/usr/bin/python3 - "$log" "$root/out/tune-bus.json" <<'PY'
import json, sys, re, socket, platform, os, datetime
txt = open(sys.argv[1], errors="replace").read()
m = re.search(r"TUNE-BUS-JSON-BEGIN\s*\n(?:\d+: )?(\{.*?\})\s*\n(?:\d+: )?TUNE-BUS-JSON-END", txt, re.S)
if not m:
    sys.exit("tune-bus-figures: no TUNE-BUS-JSON block in " + sys.argv[1])
d = json.loads(m.group(1))
d["command"] = "ctest -R tune_bus -V (bash tools/perf/tune-bus-figures.sh)"
d["where"] = "qemu VM (tools/vcan_vm, 2 vCPUs, both loops at 250 Hz)" if "in_qemu_vm" in txt else "host vcan0"
d["date"] = datetime.datetime.utcnow().strftime("%Y-%m-%dT%H:%M:%SZ")
d["machine"] = f"{socket.gethostname()} {platform.release()}, {os.cpu_count()} CPUs"
d["test_result"] = "passed" if re.search(r"tune_bus\.\w+ \.+\s+Passed", txt) else "failed"
json.dump(d, open(sys.argv[2], "w"), indent=2)
print(f"tune-bus-figures: {sys.argv[2]} (test {d['test_result']})")
PY
