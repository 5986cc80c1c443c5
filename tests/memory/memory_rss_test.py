#!/usr/bin/python3
"""Memory of the daemon in a real-time run with DDS on (issue 9: max RSS <= 20 MiB).

Asserts: exit status 0, loop.max_rss_kib (ru_maxrss: the peak of the whole run) <= the limit,
memory locked when running as root (an unlocked run would understate what the vehicle pays),
no heap allocation in the loop, and loop.sensor_to_command_us reported with samples.
Prints: max RSS, VmLck, every thread with its stack mapping (found from the stack pointer in
/proc/PID/task/TID/syscall), the loop's stack depth, and the sensor-to-command latency. Then a
shorter run with DDS off, printed only. RSS is deterministic to a few hundred KiB here (the
pages the process touches do not depend on timing); latency is printed, never asserted.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time


def mappings(pid):
    out = []
    with open(f"/proc/{pid}/maps") as f:
        for line in f:
            parts = line.split()
            lo, hi = (int(x, 16) for x in parts[0].split("-"))
            out.append((lo, hi, parts[5] if len(parts) > 5 else ""))
    return out


def thread_stacks(pid):
    """[(name, stack KiB or None)] for every thread, while the daemon runs."""
    maps = mappings(pid)
    rows = []
    for tid in sorted(os.listdir(f"/proc/{pid}/task"), key=int):
        base = f"/proc/{pid}/task/{tid}"
        try:
            name = open(f"{base}/comm").read().strip()
            fields = open(f"{base}/syscall").read().split()
        except OSError:
            continue
        size = None
        if len(fields) >= 8:  # "nr args... sp pc" while blocked in a system call
            sp = int(fields[-2], 16)
            for lo, hi, path in maps:
                if lo <= sp < hi:
                    size = (hi - lo) // 1024
                    if path == "[stack]":
                        size = f"{size} (main thread, grows on demand)"
                    break
        rows.append((name, size))
    return rows


def status_kib(pid, field):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return -1


def run(daemon, config, duration, dds, tmp):
    report = os.path.join(tmp, f"r-{'dds' if dds else 'nodds'}.json")
    cmd = [daemon, "--config", config, "--sim", "--time", "real", "--duration", str(duration),
           "--report", report, "--quiet"]
    if dds:  # loopback only: nothing leaves the machine, discovery as in tests/dds
        cmd += ["--set", "dds.enabled=true", "--set", 'dds.interface="lo"']
    print("running:", " ".join(cmd), flush=True)
    p = subprocess.Popen(cmd)
    time.sleep(min(duration * 0.6, duration - 1.0))
    threads, lck_live = [], -1
    try:
        threads = thread_stacks(p.pid)
        lck_live = status_kib(p.pid, "VmLck")
    except OSError as e:
        print(f"(could not read /proc/{p.pid}: {e})")
    rc = p.wait(timeout=duration + 60)
    r = None
    if rc == 0:
        with open(report) as f:
            r = json.load(f)
    return rc, r, threads, lck_live


def describe(label, r, threads):
    loop, rt = r["loop"], r["rt"]
    s2c = loop["sensor_to_command_us"]
    print(f"{label}: max RSS {loop['max_rss_kib']} KiB, VmLck {loop['vm_lck_kib']} KiB "
          f"(locked address space: with MCL_ONFAULT pages count only once touched), memory "
          f"locked {rt['memory_locked']}, lock on fault {rt.get('lock_on_fault')}, loop working "
          f"set faulted in {rt.get('working_set_locked_kib')} KiB")
    print(f"{label}: loop stack used {loop['stack_used_kib']} KiB, loop heap allocations "
          f"{loop['heap_allocations']}, cycles {loop['cycles']}")
    print(f"{label}: sensor-to-command us: p50 {s2c['p50']:.1f}, p99 {s2c['p99']:.1f}, "
          f"max {s2c['max']:.1f} ({s2c['samples']} samples)")
    print(f"{label}: {len(threads)} threads:")
    for name, size in threads:
        print(f"    {name:<16} stack {size if size is not None else '? (running)'} KiB")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--daemon", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--limit-kib", type=int, default=20480)
    a = ap.parse_args()
    failures = []
    with tempfile.TemporaryDirectory(prefix="spray-mem-") as tmp:
        rc, r, threads, _ = run(a.daemon, a.config, a.duration, True, tmp)
        if rc != 0:
            print(f"FAIL: daemon exit status {rc}")
            return 1
        describe("DDS on", r, threads)
        loop, rt = r["loop"], r["rt"]
        if loop["max_rss_kib"] > a.limit_kib:
            failures.append(f"max RSS {loop['max_rss_kib']} KiB > {a.limit_kib} KiB with DDS on")
        if os.geteuid() == 0 and not rt["memory_locked"]:
            failures.append(f"running as root but memory not locked: {rt['warnings']}")
        if loop["heap_allocations"] != 0:
            failures.append(f"{loop['heap_allocations']} heap allocations in the loop thread")
        if loop["sensor_to_command_us"]["samples"] < loop["cycles"] // 2:
            failures.append("sensor_to_command_us has fewer samples than half the cycles")
        rc, r, threads, _ = run(a.daemon, a.config, min(a.duration, 3.0), False, tmp)
        if rc != 0:
            failures.append(f"DDS off: daemon exit status {rc}")
        else:
            describe("DDS off", r, threads)
    for f in failures:
        print("FAIL:", f)
    if not failures:
        print("PASS")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
