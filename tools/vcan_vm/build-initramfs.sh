#!/usr/bin/env bash
# Builds (once, then reuses) the kernel and base initramfs of the vcan test VM:
#   CACHE/<kernel-package>/vmlinux    uncompressed ELF kernel (PVH boot, ~2 s)
#   CACHE/<kernel-package>/base.cpio  newc: static busybox, CAN modules, /init
#   CACHE/<kernel-package>/modules/   can, can-raw, can-dev, vcan (.ko) and their load order
#   CACHE/current                     name of the directory above
#   CACHE/uml-<version>/base.cpio     with --uml: the same root for user-mode-linux, whose
#                                     modules come with the package (/usr/lib/uml/modules/<version>)
#   CACHE/current-uml                 name of that directory
# Usage: build-initramfs.sh [--quick] [--uml] [CACHE_DIR]   (default: $VCAN_VM_CACHE or ./vcan_vm-cache)
#   --quick: trust CACHE/current instead of asking apt-cache for the newest kernel package
#            (what run-in-vm.sh does; the vcan_vm_image fixture test resolves it afresh).
# The kernel part is kept per package; base.cpio is rebuilt when init.sh, this script or
# busybox change (stamp file), which takes well under a second.
# Needs: apt-get, dpkg, busybox-static, objcopy (binutils), python3 (stdlib only), xz.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
quick="" uml=""
while [ $# -gt 0 ]; do
  case $1 in
    --quick) quick=1; shift ;;
    --uml) uml=1; shift ;;
    *) break ;;
  esac
done
cache=${1:-${VCAN_VM_CACHE:-$PWD/vcan_vm-cache}}
mkdir -p "$cache"
cache=$(cd "$cache" && pwd)

log() { echo "build-initramfs: $*" >&2; }
die() { log "error: $*"; exit 1; }

busybox=/bin/busybox
[ -x "$busybox" ] || busybox=/usr/bin/busybox
[ -x "$busybox" ] && ! ldd "$busybox" >/dev/null 2>&1 || die "$busybox missing or not static: apt-get install busybox-static"

stamp_now() { cat "$here/init.sh" "$0" "$busybox" | md5sum | cut -d' ' -f1; }

# The base root (busybox, the modules of $1/modules in the order of $1/modules/order, /init) as
# $1/base.cpio, rebuilt when its inputs change.
build_base() {
  local out=$1 stamp root
  stamp=$(stamp_now)
  if [ -s "$out/base.cpio" ] && [ "$(cat "$out/base.stamp" 2>/dev/null)" = "$stamp" ]; then
    log "cached: $out ($(cat "$out/kernel-release"))"
    return 0
  fi
  root=$(mktemp -d "$cache/.root.XXXXXX")
  mkdir -p "$root"/{bin,sbin,usr/bin,usr/sbin,proc,sys,dev,tmp,run,payload,etc,lib64,lib/x86_64-linux-gnu,lib/modules}
  cp "$busybox" "$root/bin/busybox"
  for a in $("$busybox" --list); do [ "$a" = busybox ] || ln -sf busybox "$root/bin/$a"; done
  cp "$out"/modules/*.ko "$out/modules/order" "$root/lib/modules/"
  cp "$here/init.sh" "$root/init"
  chmod 755 "$root/init"
  (cd "$root" && find . -mindepth 1 | LC_ALL=C sort | "$busybox" cpio -o -H newc 2>/dev/null) > "$out/base.cpio.tmp"
  rm -rf "$root"
  mv "$out/base.cpio.tmp" "$out/base.cpio"
  echo "$stamp" > "$out/base.stamp"
  log "built $out/base.cpio (kernel $(cat "$out/kernel-release"))"
}

if [ -n "$uml" ]; then
  # user-mode-linux: the kernel is /usr/bin/linux.uml, its modules ship with a modules.dep.
  command -v linux.uml >/dev/null || die "linux.uml missing: apt-get install user-mode-linux"
  release=$(linux.uml --version 2>/dev/null | tail -1 | tr -d '[:space:]')
  mdir=/usr/lib/uml/modules/$release
  [ -f "$mdir/modules.dep" ] || die "no $mdir/modules.dep (user-mode-linux $release)"
  out=$cache/uml-$release
  mkdir -p "$out/modules"
  order=()
  declare -A seen=()
  visit() {  # modules.dep lists a module's dependencies after the colon
    local n=$1 rel d
    [ -n "${seen[$n]:-}" ] && return 0
    seen[$n]=1
    rel=$(awk -F: -v n="/$n.ko" 'index($1, n) && substr($1, length($1) - length(n) + 1) == n {print $1; exit}' "$mdir/modules.dep")
    [ -n "$rel" ] || die "module $n not in $mdir/modules.dep"
    for d in $(awk -F: -v r="$rel" '$1 == r {print $2}' "$mdir/modules.dep"); do visit "$(basename "$d" .ko)"; done
    order+=("$n")
    cp "$mdir/$rel" "$out/modules/$n.ko"
  }
  for m in can can-raw can-dev vcan; do visit "$m"; done
  printf '%s\n' "${order[@]}" > "$out/modules/order"
  echo "$release" > "$out/kernel-release"
  build_base "$out"
  echo "uml-$release" > "$cache/current-uml"
  exit 0
fi

# The package name changes with each Debian kernel update: resolve it, never hard-code it.
pkg=""
if [ -n "$quick" ] && [ -s "$cache/current" ]; then
  pkg=$(cat "$cache/current")
else
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
fi
[ -n "$pkg" ] || die "cannot resolve the kernel package from 'apt-cache depends linux-image-amd64' (apt-get update?)"
out=$cache/$pkg
t0=$(date +%s%N)

if ! { [ -s "$out/vmlinux" ] && [ -s "$out/kernel-release" ] && [ -s "$out/modules/order" ]; }; then
  work=$(mktemp -d "$cache/.work.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  log "downloading $pkg"
  (cd "$work" && apt-get download -q "$pkg" 2>&1 | grep -v '^W: Download is performed unsandboxed' >&2) ||
    die "apt-get download $pkg failed"
  deb=$(ls "$work"/*.deb)
  log "unpacking $(basename "$deb")"
  dpkg -x "$deb" "$work/pkg"
  vmlinuz=$(ls "$work"/pkg/boot/vmlinuz-*)
  release=${vmlinuz##*/vmlinuz-}
  moddir=$work/pkg/lib/modules/$release
  mkdir -p "$work/out/modules"
  python3 "$here/extract-vmlinux.py" "$vmlinuz" "$work/out/vmlinux" >&2

  # The CAN modules in dependency order (the .deb has no modules.dep: read .modinfo).
  find_module() {  # name (dashes or underscores) -> path of the .ko (decompressed if needed)
    local n=$1 f
    f=$(find "$moddir" \( -name "$n.ko" -o -name "$n.ko.xz" -o -name "$n.ko.zst" -o -name "${n//-/_}.ko" \
          -o -name "${n//-/_}.ko.xz" -o -name "${n//_/-}.ko" -o -name "${n//_/-}.ko.xz" \) | head -1)
    [ -n "$f" ] || die "module $n not in $pkg"
    case $f in
      *.xz) xz -dc "$f" > "$work/$n.ko"; echo "$work/$n.ko" ;;
      *.zst) zstd -dcq "$f" > "$work/$n.ko"; echo "$work/$n.ko" ;;
      *) echo "$f" ;;
    esac
  }
  modinfo_depends() {
    objcopy -O binary --only-section=.modinfo "$1" /dev/stdout | tr '\0' '\n' | sed -n 's/^depends=//p' | tr ',' ' '
  }
  order=()
  declare -A seen=()
  visit() {  # depth-first: dependencies before the module
    local n=${1//_/-} path d
    [ -n "${seen[$n]:-}" ] && return 0
    seen[$n]=1
    path=$(find_module "$n")
    for d in $(modinfo_depends "$path"); do visit "$d"; done
    order+=("$n")
    cp "$path" "$work/out/modules/$n.ko"
  }
  for m in can can-raw can-dev vcan; do visit "$m"; done
  printf '%s\n' "${order[@]}" > "$work/out/modules/order"
  log "modules: ${order[*]}"
  echo "$release" > "$work/out/kernel-release"
  rm -rf "$out"
  mv "$work/out" "$out"
  rm -rf "$work"
  trap - EXIT
fi

# --- the base root: busybox, modules, /init (rebuilt when its inputs change) ----------------
build_base "$out"
echo "$pkg" > "$cache/current"
