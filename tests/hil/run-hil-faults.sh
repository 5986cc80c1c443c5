#!/usr/bin/env bash
# Host side of the HIL fault suite: runs tests/hil/hil_faults.sh where a vcan0 is (the host's, else
# the qemu VM at 250 Hz; --harness uml for user-mode-linux), and keeps the table the checker
# prints between markers as OUT/hil-faults.json and OUT/hil-faults.md.
#   bash tests/hil/run-hil-faults.sh [--build DIR]      by hand: the binaries of DIR (build/),
#                                                       the table to out/, the VM cache DIR/vcan_vm
#   run-hil-faults.sh --out DIR [--harness uml|qemu] [--cache DIR] --file F...   (ctest passes these)
# Env: HIL_RATE_HZ overrides the loop rate (default: 1000 on the host and in UML, 250 in qemu).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
out="" harness=${VCAN_VM_HARNESS:-} args=() build=""
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=$2; shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    --build) build=$(cd "$2" && pwd); shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
if [ ${#args[@]} -eq 0 ] || [ -n "$build" ]; then  # by hand: everything from the build tree
  b=${build:-$src/build}
  out=${out:-$src/out}
  args+=(--cache "$b/vcan_vm")
  for f in "$b/daemon/spray-rigd" "$b/tools/rig_sim/spray-rig-sim" "$b/tools/spray_telemetry/spray-telemetry" \
           "$b/tests/hil/hil_faults_check" "$src/config/rig-a.toml" "$src/config/rig-a.dbc" \
           "$here/hil_faults.sh" "$here/faults.toml" "$here/resume.toml" $(command -v chrt || true); do
    args+=(--file "$f")
  done
fi
if [ -z "$harness" ]; then
  harness=qemu  # user-mode-linux does not keep the loops on time (tools/vcan_vm/README.md)
fi
rate=${HIL_RATE_HZ:-}
if [ -z "$rate" ]; then
  if [ "$harness" = qemu ] && ! ip link show vcan0 >/dev/null 2>&1; then rate=250; else rate=1000; fi
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
set +e
# DDS and mlockall: the daemon locks more than the default 512 MB guest holds with DDS on.
bash "$here/../../tools/vcan_vm/run-on-vcan.sh" --name hil_faults --harness "$harness" --mem 1536 \
  --timeout 220 --smp 2 "${args[@]}" -- env HIL_RATE_HZ="$rate" sh ./hil_faults.sh | tee "$log"
rc=${PIPESTATUS[0]}
set -e
if [ -n "$out" ]; then
  mkdir -p "$out"
  sed -n '/^HIL-FAULTS-JSON-BEGIN$/,/^HIL-FAULTS-JSON-END$/p' "$log" | sed '1d;$d' > "$out/hil-faults.json.tmp"
  sed -n '/^HIL-FAULTS-MD-BEGIN$/,/^HIL-FAULTS-MD-END$/p' "$log" | sed '1d;$d' > "$out/hil-faults.md.tmp"
  if [ -s "$out/hil-faults.json.tmp" ]; then
    mv "$out/hil-faults.json.tmp" "$out/hil-faults.json"
    { echo "# HIL fault suite on vcan ($harness, loops at $rate Hz, $(date -u +%Y-%m-%dT%H:%MZ))"; echo
      echo "Command: \`ctest --test-dir build -L hil_full -V\` (tests/hil/hil_faults.sh)."; echo
      cat "$out/hil-faults.md.tmp"; } > "$out/hil-faults.md"
    echo "hil_faults: table in $out/hil-faults.json and $out/hil-faults.md"
  else
    echo "hil_faults: no table in the guest's output" >&2
  fi
  rm -f "$out/hil-faults.json.tmp" "$out/hil-faults.md.tmp"
fi
exit "$rc"
