#!/usr/bin/env bash
# Runs a command where a vcan0 exists: on the host when its kernel has AF_CAN and vcan0 is
# there, otherwise inside the qemu VM (run-in-vm.sh). Prints which, for the test log.
#
# Usage: run-on-vcan.sh [options] -- CMD ARGS...
#   --file PATH     copy PATH into the payload dir (repeatable); CMD runs in that dir, so
#                   ./NAME is the copied file (host and VM alike)
#   --name NAME     label for the log lines (default: basename of CMD)
#   --cache DIR     VM image cache (default $VCAN_VM_CACHE or ./vcan_vm-cache)
#   --timeout S     VM timeout (run-in-vm.sh, default 150)
#   --smp N         VM CPUs (run-in-vm.sh, default 1)
#   --mem MB        VM memory (run-in-vm.sh, default 512)
#   --harness H     qemu or uml (run-in-vm.sh; default $VCAN_VM_HARNESS, else qemu)
#   --prepare-only  only make sure the VM image exists (nothing to do when the host has vcan0)
# Env: VCAN_FORCE_VM=1 uses the VM even when the host has vcan0.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
files=() vm_opts=() name="" prepare_only="" harness=${VCAN_VM_HARNESS:-qemu}
cache=${VCAN_VM_CACHE:-$PWD/vcan_vm-cache}
while [ $# -gt 0 ]; do
  case $1 in
    --file) files+=("$2"); shift 2 ;;
    --name) name=$2; shift 2 ;;
    --cache) cache=$2; shift 2 ;;
    --timeout) vm_opts+=(--timeout "$2"); shift 2 ;;
    --smp) vm_opts+=(--smp "$2"); shift 2 ;;
    --mem) vm_opts+=(--mem "$2"); shift 2 ;;
    --harness) vm_opts+=(--harness "$2"); harness=$2; shift 2 ;;
    --prepare-only) prepare_only=1; shift ;;
    --) shift; break ;;
    *) echo "run-on-vcan: unknown argument $1 (the command goes after --)" >&2; exit 2 ;;
  esac
done

host_has_vcan() {
  [ -z "${VCAN_FORCE_VM:-}" ] || return 1
  ip link show vcan0 >/dev/null 2>&1 || return 1
  # vcan0 present; also make sure CAN_RAW sockets work (can-raw may be missing).
  if command -v python3 >/dev/null; then
    python3 -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()' 2>/dev/null
  fi
}

if [ -n "$prepare_only" ]; then
  if host_has_vcan; then
    echo "run-on-vcan: host has AF_CAN and vcan0: no VM image needed"
    exit 0
  fi
  t0=$(date +%s%N)
  "$here/build-initramfs.sh" "$cache"
  echo "run-on-vcan: VM image ready in $(( ($(date +%s%N) - t0) / 1000000 )) ms"
  exit 0
fi

[ $# -gt 0 ] || { echo "run-on-vcan: no command (give it after --)" >&2; exit 2; }
[ -n "$name" ] || name=$(basename "$1")
payload=$(mktemp -d "${TMPDIR:-/tmp}/vcan-payload.XXXXXX")
trap 'rm -rf "$payload"' EXIT
for f in "${files[@]}"; do
  [ -e "$f" ] || { echo "run-on-vcan: payload file $f does not exist" >&2; exit 2; }
  cp -aL "$f" "$payload/"
done

t0=$(date +%s%N)
if host_has_vcan; then
  echo "$name: ran on the host's vcan0 (host kernel has AF_CAN)"
  set +e
  (cd "$payload" && "$@")
  rc=$?
  set -e
  echo "$name: exit $rc on host in $(( ($(date +%s%N) - t0) / 1000000 )) ms"
else
  echo "$name: ran inside the $harness VM (host kernel has no AF_CAN)"
  set +e
  "$here/run-in-vm.sh" --cache "$cache" "${vm_opts[@]}" "$payload" -- "$@"
  rc=$?
  set -e
  echo "$name: exit $rc, VM total (prepare + boot + run) $(( ($(date +%s%N) - t0) / 1000000 )) ms"
fi
exit $rc
