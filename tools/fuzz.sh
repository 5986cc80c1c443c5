#!/usr/bin/env bash
# Runs every libFuzzer harness of tests/fuzz/ (docs/design.md, "Fuzzing"), one at a time, with its seed
# corpus and dictionary, and prints per target the executions, exec/s, coverage (cov/ft from
# libFuzzer's last stats line) and crashes. Writes out/fuzz-summary.json. Exits 1 if any target
# crashed (or, with --runs, fell short of its executions).
#
#   tools/fuzz.sh [SECONDS_PER_TARGET]          time mode (default 60 s per target)
#   tools/fuzz.sh --runs N [--max-seconds S]    run-count mode: N executions per target (the
#                                               documented long run is --runs 1000000), each
#                                               target bounded by S seconds (default 3600)
#   BUILD_DIR=build-fuzz  FUZZ_TARGETS="dbc_parser candump_log"  MAX_CRASHES=3  JOBS=2
#   FUZZ_TIMEOUT=10 (libFuzzer -timeout, s: under nice -n 19 on a loaded machine an input that runs
#   in 20-150 ms was once starved past 10 s; rerun a timeout-* on its own before calling it a hang)
#
# Clang with ASan + UBSan + libFuzzer (-DSPRAY_FUZZ=ON). New corpus entries go to
# out/fuzz/<target>/corpus (the checked-in seeds in tests/fuzz/corpus/ are only read; a
# "finding-*" one that still fails is left out so that it does not stop the run), crashes,
# timeouts and OOMs to out/fuzz/<target>/ (crash-*, timeout-*, oom-*, leak-*), the libFuzzer log
# to out/fuzz/<target>/fuzz.log. After a crash the target is restarted for the rest of its time
# (or executions), up to MAX_CRASHES artifacts. To keep a finding as a regression test, minimise
# it and copy it into tests/fuzz/corpus/<target>/finding-<what>:
#   build-fuzz/tests/fuzz/fuzz_<target> -minimize_crash=1 -runs=20000 out/fuzz/<target>/crash-...
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { echo "usage: tools/fuzz.sh [SECONDS_PER_TARGET] | --runs N [--max-seconds S]" >&2; exit 2; }
SECONDS_PER_TARGET=60
RUNS=0
while [ $# -gt 0 ]; do
  case $1 in
    --runs) [ $# -ge 2 ] || usage; RUNS=$2; SECONDS_PER_TARGET=3600; shift 2 ;;
    --max-seconds) [ $# -ge 2 ] || usage; MAX_SECONDS=$2; shift 2 ;;
    -h|--help) sed -n 2,20p "$0"; exit 0 ;;
    *) SECONDS_PER_TARGET=$1; shift ;;
  esac
done
[ -n "${MAX_SECONDS:-}" ] && SECONDS_PER_TARGET=$MAX_SECONDS
BUILD=${BUILD_DIR:-build-fuzz}
JOBS=${JOBS:-$(nproc)}
MAX_CRASHES=${MAX_CRASHES:-3}
TARGETS=${FUZZ_TARGETS:-"dbc_parser candump_log can_devices rig_config scenario_toml command_validator"}
if ! [[ $SECONDS_PER_TARGET =~ ^[0-9]+$ ]] || [ "$SECONDS_PER_TARGET" -lt 1 ] ||
   ! [[ $RUNS =~ ^[0-9]+$ ]]; then
  usage
fi

# --- what the build needs: the project's packages, clang and the libFuzzer runtime -----------
bash tools/install-deps.sh
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
missing=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "fuzz: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# --- configure and build the harnesses -----------------------------------------------------------
# The tree the harnesses are built from (the summary's commit; "+" if it had uncommitted changes).
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
[ "$commit" = unknown ] || git diff --quiet HEAD -- || commit="$commit+"
mkdir -p "$BUILD"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
CC=clang CXX=clang++ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
  -DSPRAY_FUZZ=ON -DSPRAY_SANITIZE=fuzzer-no-link,address,undefined >"$BUILD/fuzz-configure.log" 2>&1 ||
  { cat "$BUILD/fuzz-configure.log"; exit 1; }
bins=()
for t in $TARGETS; do bins+=("fuzz_$t"); done
cmake --build "$BUILD" -j "$JOBS" --target "${bins[@]}"

# --- run -----------------------------------------------------------------------------------------
export SPRAY_SOURCE_DIR=$PWD
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
summary=()
json_rows=()
any_crash=0
any_short=0
for t in $TARGETS; do
  bin="$BUILD/tests/fuzz/fuzz_$t"
  out="out/fuzz/$t"
  mkdir -p "$out/corpus"
  : >"$out/fuzz.log"
  # The checked-in seeds. An input of a past finding ("finding-*") that still fails is left out
  # (as a seed it would stop every run at once) and counted as an open finding.
  rm -rf "$out/seeds"
  mkdir -p "$out/seeds"
  known=0
  for f in tests/fuzz/corpus/"$t"/*; do
    case "$(basename "$f")" in
      finding-*)
        if ! "$bin" -runs=1 -artifact_prefix="$out/seeds-check-" "$f" >/dev/null 2>&1; then
          known=$((known + 1))
          rm -f "$out"/seeds-check-*
          continue
        fi ;;
    esac
    cp "$f" "$out/seeds/"
  done
  dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  artifacts() { find "$out" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'leak-*' \) | sort; }
  before=$(artifacts)
  start=$(date +%s)
  execs=0 crashes=0 cov=- ft=- corpus=-
  new_artifacts=""
  while :; do
    left=$((SECONDS_PER_TARGET - ($(date +%s) - start)))
    [ "$left" -ge 1 ] || break
    runs_arg=()
    if [ "$RUNS" -gt 0 ]; then
      [ "$execs" -lt "$RUNS" ] || break
      runs_arg=(-runs=$((RUNS - execs)))
      echo "fuzz: $t: $((RUNS - execs)) executions, at most ${left} s" >&2
    else
      echo "fuzz: $t: ${left} s" >&2
    fi
    set +e
    "$bin" "$out/corpus" "$out/seeds" "${dict[@]}" "${runs_arg[@]}" -max_total_time="$left" -timeout="${FUZZ_TIMEOUT:-10}" \
      -rss_limit_mb=2560 -print_final_stats=1 -artifact_prefix="$out/" >"$out/run.log" 2>&1
    rc=$?
    set -e
    cat "$out/run.log" >>"$out/fuzz.log"
    # The run's last stats line ("#N DONE cov: C ft: F corp: K/..." or the last pulse before a crash).
    run_execs=$(grep -a '^stat::number_of_executed_units:' "$out/run.log" | tail -1 | awk '{print $2}')
    last=$(grep -aE '^#[0-9]+' "$out/run.log" | tail -1)
    [ -n "$last" ] && cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<<"$last") &&
      ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<<"$last") && corpus=$(sed -nE 's/.* corp: ([0-9]+)\/.*/\1/p' <<<"$last")
    if [ -z "$run_execs" ] && [ -n "$last" ]; then run_execs=$(sed -nE 's/^#([0-9]+).*/\1/p' <<<"$last"); fi
    execs=$((execs + ${run_execs:-0}))
    echo "fuzz.sh: run ended, rc=$rc" >>"$out/fuzz.log"
    new_artifacts=$(comm -13 <(echo "$before") <(artifacts) || true)
    crashes=$(grep -c . <<<"$new_artifacts" || true)
    if [ "$rc" -eq 0 ]; then break; fi
    if [ "$crashes" -eq 0 ]; then
      echo "fuzz: $t exited with $rc and left no artifact; see $out/fuzz.log" >&2
      crashes=1
      break
    fi
    [ "$crashes" -ge "$MAX_CRASHES" ] && break
  done
  secs=$(( $(date +%s) - start ))
  rate=$(( secs > 0 ? execs / secs : execs ))
  [ "$crashes" -gt 0 ] && any_crash=1
  short=0
  if [ "$RUNS" -gt 0 ] && [ "$execs" -lt "$RUNS" ]; then short=1; any_short=1; fi
  json_rows+=("$(printf '{"target": "%s", "seconds": %d, "executions": %d, "exec_per_s": %d, "cov": "%s", "ft": "%s", "corpus": "%s", "crashes": %d, "open_findings": %d, "short_of_runs": %s}' \
    "$t" "$secs" "$execs" "$rate" "$cov" "$ft" "$corpus" "$crashes" "$known" "$([ $short -eq 1 ] && echo true || echo false)")")
  summary+=("$(printf '%-18s %5s s %11s execs %8s exec/s  cov %6s  ft %7s  corpus %5s  crashes %s%s' \
    "$t" "$secs" "$execs" "$rate" "$cov" "$ft" "$corpus" "$crashes" \
    "$([ "$known" -gt 0 ] && echo " (open findings in the corpus, not seeded: $known)")")")
  if [ -n "$new_artifacts" ]; then
    while read -r a; do [ -n "$a" ] && summary+=("    $a"); done <<<"$new_artifacts"
  fi
done

mode="${SECONDS_PER_TARGET} s per target"
[ "$RUNS" -gt 0 ] && mode="$RUNS executions per target (at most ${SECONDS_PER_TARGET} s each)"
mkdir -p out
{
  printf '{"date": "%s", "machine": "%s", "cpus": %d, "mode": "%s", "runs": %d, "max_seconds": %d,\n' \
    "$(date -u +%FT%TZ)" "$(uname -n) $(uname -r)" "$(nproc)" "$mode" "$RUNS" "$SECONDS_PER_TARGET"
  printf ' "command": "tools/fuzz.sh %s", "commit": "%s",\n "targets": [\n  ' \
    "$([ "$RUNS" -gt 0 ] && echo "--runs $RUNS" || echo "$SECONDS_PER_TARGET")" "$commit"
  (IFS=$'\n'; echo "${json_rows[*]}") | paste -sd, | sed 's/},{/},\n  {/g'
  printf ' ]}\n'
} >out/fuzz-summary.json
echo
echo "fuzz: $mode, clang libFuzzer + ASan + UBSan ($BUILD)"
printf '%s\n' "${summary[@]}"
echo "fuzz: summary in out/fuzz-summary.json"
if [ "$any_crash" -ne 0 ]; then
  echo "fuzz: crashes found (logs in out/fuzz/<target>/fuzz.log)"
  exit 1
fi
if [ "$any_short" -ne 0 ]; then
  echo "fuzz: some targets ran fewer than $RUNS executions within ${SECONDS_PER_TARGET} s"
  exit 1
fi
echo "fuzz: no crash"
