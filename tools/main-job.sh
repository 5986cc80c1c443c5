#!/usr/bin/env bash
# The main job on the embedded default, on a fresh machine: install what is missing, build,
# then run the real daemon (SCHED_FIFO loop thread, supervisor, DDS telemetry) for 40 s of wall
# clock against the simulated Rig A on the field-pass scenario. It prints a status line every
# second, then the report, and writes out/field-pass.{json,csv,png}.
# Extra arguments go to spray-rigd (e.g. --controller smc1, --time simulated).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$BUILD" -j "$(nproc)" --target spray-rigd spray-telemetry
mkdir -p out
# Real time unless the caller gives --time itself (CLI11 takes the option once).
time_arg=(--time real)
for a in "$@"; do case $a in --time|--time=*) time_arg=() ;; esac; done
"$BUILD/daemon/spray-rigd" --config config/rig-a.toml --sim "${time_arg[@]}" \
  --scenario config/scenarios/field-pass.toml --set dds.enabled=true \
  --telemetry-csv out/field-pass.csv --report out/field-pass.json --plot out/field-pass.png "$@"
echo "main job: report out/field-pass.json, plot out/field-pass.png"
