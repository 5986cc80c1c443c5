#!/usr/bin/python3
"""Real-time run of the daemon on the wall clock (1 kHz, SCHED_FIFO when root).

Asserts behaviour only: no heap allocation in the loop, SCHED_FIFO achieved when running as
root, and about one cycle per millisecond (10000 +- 5 % in 10 s). The latency figures are
printed, never asserted: they depend on the machine and its load (benchmarks.md: compare them
to cyclictest in the same run, tools/bench/rt_report.sh).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--daemon", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--duration", type=float, default=10.0)
    a = ap.parse_args()

    with tempfile.TemporaryDirectory(prefix="spray-rt-") as tmp:
        report_path = os.path.join(tmp, "r.json")
        cmd = [a.daemon, "--config", a.config, "--sim", "--time", "real",
               "--duration", str(a.duration), "--report", report_path, "--quiet"]
        print("running:", " ".join(cmd))
        rc = subprocess.run(cmd, timeout=a.duration + 60).returncode
        if rc != 0:
            print(f"FAIL: daemon exit status {rc}")
            return 1
        with open(report_path) as f:
            r = json.load(f)

    loop, rt, lat = r["loop"], r["rt"], r["loop"]["wakeup_latency_us"]
    work = loop["cycle_work_us"]
    expected = a.duration * 1000.0
    print(f"time mode {r['time']}, {r['duration_s']:.3f} s, {loop['cycles']} cycles "
          f"(expected {expected:.0f}), {loop['overruns']} overruns, {loop['skipped']} skipped, "
          f"max overrun streak {loop['max_overrun_streak']}")
    print(f"rt: sched_fifo {rt['sched_fifo']}, priority {rt['priority']}, memory locked "
          f"{rt['memory_locked']}, warnings {rt['warnings'] or 'none'}")
    print(f"wake-up latency us: p50 {lat['p50']:.1f}, p99 {lat['p99']:.1f}, "
          f"p99.9 {lat['p999']:.1f}, max {lat['max']:.1f} ({lat['samples']} samples)")
    print(f"cycle work us: p50 {work['p50']:.1f}, p99 {work['p99']:.1f}, max {work['max']:.1f}")
    print(f"CPU {loop['cpu_pct']:.2f} %, max RSS {loop['max_rss_kib']} KiB, "
          f"loop heap allocations {loop['heap_allocations']}")

    failures = []
    if r["time"] != "real":
        failures.append(f"time mode is {r['time']}, not real")
    if loop["heap_allocations"] != 0:
        failures.append(f"{loop['heap_allocations']} heap allocations in the loop thread")
    if os.geteuid() == 0 and not rt["sched_fifo"]:
        failures.append(f"running as root but not SCHED_FIFO: {rt['warnings']}")
    if abs(loop["cycles"] - expected) > 0.05 * expected:
        failures.append(f"{loop['cycles']} cycles, not {expected:.0f} +- 5 %")
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print("PASS")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
