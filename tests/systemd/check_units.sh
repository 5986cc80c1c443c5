#!/usr/bin/env bash
# Offline checks of the shipped systemd files (no running systemd needed).
#   check_units.sh verify   <systemd-dir> <unit> [exec-start-binary]
#   check_units.sh security <systemd-dir> <unit> <max-exposure>
#   check_units.sh network  <systemd-dir> <file.network>
# `verify` needs ExecStart's binary to exist, so the unit is checked as a copy whose
# /usr/sbin/spray-rigd (or /usr/bin/spray-dashboard) is replaced by the built binary (or /bin/true when it is not built).
set -euo pipefail
mode=$1 dir=$2 unit=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

stage() {  # copy the unit (a template instance maps to its template file)
  local file=$unit
  [[ $unit =~ ^([^@]+@)[^.]+(\..+)$ ]] && file="${BASH_REMATCH[1]}${BASH_REMATCH[2]}"
  cp "$dir/$file" "$tmp/$file"
  local bin=${1:-}
  if [[ -z $bin || ! -x $bin ]]; then bin=/bin/true; fi
  sed -i -E "s#^ExecStart=/usr/s?bin/spray-(rigd|dashboard)#ExecStart=$bin#" "$tmp/$file"
}

case $mode in
  verify)
    stage "${4:-}"
    # Exit status alone misses warnings such as "Unknown key ... ignoring": any output fails.
    out=$(cd "$tmp" && systemd-analyze verify --man=no "./$unit" 2>&1) || { echo "$out"; exit 1; }
    if [[ -n $out ]]; then echo "systemd-analyze verify $unit reported:"; echo "$out"; exit 1; fi
    echo "systemd-analyze verify $unit: clean"
    ;;
  security)
    max=$4
    stage ""
    out=$(cd "$tmp" && systemd-analyze security --offline=yes --no-pager "./$unit" 2>&1) || true
    exposure=$(sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p' <<<"$out")
    if [[ -z $exposure ]]; then echo "no exposure figure in:"; echo "$out"; exit 1; fi
    echo "EXPOSURE $unit $exposure (limit $max)"
    grep '✗' <<<"$out" || true  # what is left open, for the log
    awk -v e="$exposure" -v m="$max" 'BEGIN { exit !(e <= m) }' || {
      echo "exposure $exposure > $max"; exit 1; }
    ;;
  network)
    f="$dir/$unit"
    # systemd has no offline checker for .network files: check the keys that matter for ISO 11783.
    grep -qx 'Name=can0' "$f" || { echo "$unit: no [Match] Name=can0"; exit 1; }
    grep -qx 'BitRate=250K' "$f" || { echo "$unit: BitRate must be 250K (ISO 11783)"; exit 1; }
    grep -qE '^RestartSec=[0-9]+ms$' "$f" || { echo "$unit: no bus-off RestartSec"; exit 1; }
    bad=$(grep -vE '^(#.*|\[(Match|CAN|Link)\]|Name=.*|BitRate=.*|SamplePoint=.*|RestartSec=.*|RequiredForOnline=.*|)$' "$f" || true)
    if [[ -n $bad ]]; then echo "$unit: unexpected lines:"; echo "$bad"; exit 1; fi
    echo "$unit: CAN 250K on can0 with bus-off restart"
    ;;
  *) echo "unknown mode $mode"; exit 2 ;;
esac
