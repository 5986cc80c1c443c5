#!/usr/bin/env bash
# Runs a payload inside a qemu VM whose Debian kernel has CAN + vcan0/vcan1 up (or, with
# --harness uml, inside Debian's user-mode-linux kernel), streams the guest console to stdout and
# exits with the guest's exit code.
#
# Usage: run-in-vm.sh [options] PAYLOAD_DIR [-- CMD ARGS...]
#   PAYLOAD_DIR is copied to /payload in the guest (binaries, configs, scripts). Without
#   "-- CMD", PAYLOAD_DIR/run.sh is run; with it, CMD runs in /payload (a relative CMD like
#   ./my_test is the copied file). Every ELF in PAYLOAD_DIR gets its .so files and the loader
#   (from ldd); can-utils candump, cansend, cangen, canplayer are in /usr/bin.
# Options:
#   --cache DIR     kernel/initramfs cache (default $VCAN_VM_CACHE, else ./vcan_vm-cache);
#                   built on first use by build-initramfs.sh
#   --timeout S     kill qemu after S seconds (default $VCAN_VM_TIMEOUT or 150)
#   --bin FILE      also install host executable FILE (+ its libs) as /usr/local/bin/NAME
#   --smp N         guest CPUs (default 1; >1 adds tsc=reliable, see platform.md)
#   --mem MB        guest memory (default 512)
#   --harness H     qemu (default, or $VCAN_VM_HARNESS) or uml: user-mode-linux runs the guest
#                   kernel as a host process (no emulated CPU; one guest CPU, --smp ignored);
#                   its exit status does not carry the guest's, the marker line does
#                   (tools/vcan_vm/README.md, "Harnesses")
# Exit status: the guest's; 124 on timeout; 1 if the result marker is missing.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cache=${VCAN_VM_CACHE:-$PWD/vcan_vm-cache}
timeout_s=${VCAN_VM_TIMEOUT:-150}
smp=1 mem=512
harness=${VCAN_VM_HARNESS:-qemu}
extra_bins=()
while [ $# -gt 0 ]; do
  case $1 in
    --cache) cache=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --bin) extra_bins+=("$2"); shift 2 ;;
    --smp) smp=$2; shift 2 ;;
    --mem) mem=$2; shift 2 ;;
    --harness) harness=$2; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    --) break ;;
    -*) echo "run-in-vm: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -ge 1 ] || { echo "usage: run-in-vm.sh [options] PAYLOAD_DIR [-- CMD ARGS...]" >&2; exit 2; }
payload=$1; shift
[ -d "$payload" ] || { echo "run-in-vm: payload dir $payload does not exist" >&2; exit 2; }
cmd=()
if [ $# -gt 0 ]; then
  [ "$1" = "--" ] || { echo "run-in-vm: expected -- before the command, got $1" >&2; exit 2; }
  shift; cmd=("$@")
fi
case $harness in
  qemu) command -v qemu-system-x86_64 >/dev/null || { echo "run-in-vm: qemu-system-x86_64 missing (apt-get install qemu-system-x86)" >&2; exit 2; } ;;
  uml) command -v linux.uml >/dev/null || { echo "run-in-vm: linux.uml missing (apt-get install user-mode-linux)" >&2; exit 2; } ;;
  *) echo "run-in-vm: --harness must be qemu or uml, got $harness" >&2; exit 2 ;;
esac

t_start=$(date +%s%N)
# The fixture test (or a first run) builds the image; --quick skips apt-cache when cached.
if [ "$harness" = uml ]; then
  "$here/build-initramfs.sh" --uml "$cache" 2>&1 | sed 's/^/  /' >&2
  img=$cache/$(cat "$cache/current-uml")
else
  "$here/build-initramfs.sh" --quick "$cache" 2>&1 | sed 's/^/  /' >&2
  img=$cache/$(cat "$cache/current")
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/vcan-vm.XXXXXX")
trap 'rm -rf "$work"' EXIT
root=$work/root
mkdir -p "$root/payload" "$root/usr/bin" "$root/usr/local/bin"
cp -a "$payload/." "$root/payload/"

copy_libs() {  # the .so files and loader an ELF needs, at the paths ldd names
  local f=$1 lib
  ldd "$f" >/dev/null 2>&1 || return 0  # static or not an executable
  for lib in $(ldd "$f" | awk '/=> \// {print $3} /^[ \t]*\// {print $1}'); do
    [ -e "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
while IFS= read -r -d '' f; do
  if head -c4 "$f" | grep -q 'ELF'; then
    objcopy --strip-debug "$f" 2>/dev/null || true  # debug info only slows the guest's unpack
    copy_libs "$f"
  fi
done < <(find "$root/payload" -type f -print0)
for t in candump cansend cangen canplayer; do
  p=$(command -v "$t" || true)
  [ -n "$p" ] && cp -L "$p" "$root/usr/bin/$t" && copy_libs "$p"
done
for b in "${extra_bins[@]}"; do
  cp -L "$b" "$root/usr/local/bin/$(basename "$b")"; copy_libs "$b"
done
if [ ${#cmd[@]} -gt 0 ]; then
  { echo '#!/bin/sh'; echo 'cd /payload'; printf 'exec'; printf ' %q' "${cmd[@]}"; echo; } > "$root/payload/run.sh"
fi
[ -f "$root/payload/run.sh" ] || { echo "run-in-vm: no run.sh in $payload and no -- CMD" >&2; exit 2; }

# Second newc archive appended to the cached base one: the kernel unpacks both.
(cd "$root" && find . -mindepth 1 | LC_ALL=C sort | busybox cpio -o -H newc 2>/dev/null) > "$work/payload.cpio"
cat "$img/base.cpio" "$work/payload.cpio" > "$work/initrd.cpio"

append="console=ttyS0 quiet panic=-1"
[ "$smp" -gt 1 ] && append="$append tsc=reliable"
t_boot=$(date +%s%N)
set +e
if [ "$harness" = uml ]; then
  # The console on stdin/stdout, no other channels; its pid file and socket under $work.
  mkdir -p "$work/uml"
  timeout --kill-after=5 "$timeout_s" linux.uml mem="${mem}M" initrd="$work/initrd.cpio" \
    rdinit=/init umid=vcan-vm uml_dir="$work/uml" con0=fd:0,fd:1 con=null quiet panic=-1 \
    </dev/null 2>&1 | tr -d '\r' | tee "$work/console.log"
  qemu_rc=${PIPESTATUS[0]}
  [ "$qemu_rc" -eq 124 ] || [ "$qemu_rc" -eq 137 ] || qemu_rc=0  # carries nothing: the marker does
else
  timeout --kill-after=5 "$timeout_s" qemu-system-x86_64 \
    -accel tcg -smp "$smp" -m "$mem" -nographic -no-reboot -nodefaults -serial stdio \
    -kernel "$img/vmlinux" -initrd "$work/initrd.cpio" -append "$append" \
    -device isa-debug-exit,iobase=0xf4,iosize=0x04 </dev/null | tr -d '\r' | tee "$work/console.log"
  qemu_rc=${PIPESTATUS[0]}
fi
set -e
t_end=$(date +%s%N)
ms() { echo $(( ($2 - $1) / 1000000 )); }
marker=$(sed -n 's/.*VCAN-VM-RESULT: \([0-9][0-9]*\)$/\1/p' "$work/console.log" | tail -1)
echo "run-in-vm: $harness exited $qemu_rc; prepare $(ms "$t_start" "$t_boot") ms, boot+run $(ms "$t_boot" "$t_end") ms" >&2
if [ "$qemu_rc" -eq 124 ] || [ "$qemu_rc" -eq 137 ]; then
  echo "run-in-vm: TIMEOUT after ${timeout_s}s${marker:+ (guest had reported $marker)}" >&2
  exit 124
fi
if [ -z "$marker" ]; then
  echo "run-in-vm: no VCAN-VM-RESULT marker on the console: guest crashed or never ran the payload" >&2
  exit 1
fi
# isa-debug-exit makes qemu exit with (code << 1) | 1; a mismatch means something else ended it.
if [ "$qemu_rc" -ne $(( (marker << 1) | 1 )) ] && [ "$qemu_rc" -ne 0 ]; then
  echo "run-in-vm: warning: qemu status $qemu_rc does not match guest code $marker" >&2
fi
exit "$marker"
