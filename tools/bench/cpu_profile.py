#!/usr/bin/env python3
"""Where spray-rigd's CPU goes, per loop cycle and per thread, in the mode rt_report.sh runs
(--sim --time real, DDS on): figures that hold on a shared machine.

  tools/bench/cpu_profile.py [--daemon PATH] [--config FILE] [--duration S] [--json OUT]
                             [--no-callgrind] [--no-wakeups]

1. Instructions (valgrind --tool=callgrind, per thread; user space only, deterministic):
   a simulated-time run of the same loop gives instructions per loop cycle, split into the
   control cycle and the simulated rig; a real-time run gives the io thread's instructions per
   second and per wake-up.
2. Wake-ups (from /proc/PID/task/*/status, voluntary context switches) and CPU (schedstat) per
   thread in a real-time run without valgrind, beside cyclictest's own thread at the same
   priority and interval: the CPU one 1 kHz wake-up costs on this machine is the floor of any
   1 kHz loop. CPU % moves with the machine's load; wake-ups per second do not.
Needs root (SCHED_FIFO), valgrind and cyclictest (rt-tests).
"""
import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def callgrind(daemon_cmd, out_dir, tag):
    """Runs daemon_cmd under callgrind, one profile per thread; returns {thread role: file}."""
    prefix = os.path.join(out_dir, f"{tag}.cg")
    subprocess.run(["valgrind", "--tool=callgrind", "--separate-threads=yes",
                    f"--callgrind-out-file={prefix}.%p"] + daemon_cmd,
                   cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    roles = {}
    for f in sorted(glob.glob(prefix + ".*-*")):
        text = open(f, errors="replace").read()
        total = int(re.search(r"^summary:\s*(\d+)", text, re.M).group(1))
        role = ("loop" if "run_control_loop" in text else
                "io" if "IoWorker::run" in text else
                "main" if "run_daemon" in text and "sized_thread_entry" not in text else "other")
        if role in roles and role != "other":
            role = "other"
        if role == "other":
            roles["other"] = roles.get("other", (None, 0))
            roles["other"] = (None, roles["other"][1] + total)
        else:
            roles[role] = (f, total)
    return roles


def inclusive(profile, names):
    """Inclusive instruction counts of the functions whose name contains each of names."""
    out = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", profile],
                         capture_output=True, text=True).stdout
    res = {}
    for n in names:
        best = 0
        for line in out.splitlines():
            m = re.match(r"\s*([\d,]+)\s+\(", line)
            if m and n in line:
                best = max(best, int(m.group(1).replace(",", "")))
        res[n] = best
    return res


def proc_snapshot(pid):
    snap = {}
    for t in glob.glob(f"/proc/{pid}/task/*"):
        try:
            comm = open(f"{t}/comm").read().strip()
            run_ns = int(open(f"{t}/schedstat").read().split()[0])
            vol = int(re.search(r"^voluntary_ctxt_switches:\s*(\d+)", open(f"{t}/status").read(), re.M).group(1))
        except (OSError, AttributeError):
            continue
        snap[os.path.basename(t)] = (comm, run_ns, vol)
    return snap


def per_thread(cmd, duration, settle=1.5):
    """Runs cmd, samples every thread between settle and duration - settle s; CPU % and wake-ups/s."""
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(settle)
    t0, s0 = time.monotonic(), proc_snapshot(p.pid)
    time.sleep(max(1.0, duration - 2 * settle))
    t1, s1 = time.monotonic(), proc_snapshot(p.pid)
    p.wait()
    span = t1 - t0
    rows = {}
    for tid, (comm, run1, vol1) in s1.items():
        if tid not in s0:
            continue
        _, run0, vol0 = s0[tid]
        r = rows.setdefault(comm, [0.0, 0.0])
        r[0] += (run1 - run0) / span / 1e7
        r[1] += (vol1 - vol0) / span
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--daemon", default=os.path.join(ROOT, "build/daemon/spray-rigd"))
    ap.add_argument("--config", default=os.path.join(ROOT, "config/rig-a.toml"))
    ap.add_argument("--duration", type=float, default=8.0, help="real-time runs, s (default 8)")
    ap.add_argument("--json", help="write the figures here too")
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument("--no-wakeups", action="store_true")
    a = ap.parse_args()
    base = [a.daemon, "--config", a.config, "--sim", "--set", "dds.enabled=true", "--quiet"]
    res = {"daemon": a.daemon}
    tmp = tempfile.mkdtemp(prefix="spray-cpu-profile.")
    print(f"machine: {os.uname().nodename} {os.uname().release}, {os.cpu_count()} CPUs, "
          f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"daemon: {a.daemon}")

    if not a.no_callgrind and shutil.which("valgrind"):
        # a. The loop per cycle, simulated time (the same ControlLoop::cycle and simulated rig).
        rep = os.path.join(tmp, "sim.json")
        roles = callgrind(base + ["--duration", "10", "--report", rep], tmp, "sim")
        cycles = json.load(open(rep))["loop"]["cycles"]
        loop_file, loop_ir = roles["loop"]
        inc = inclusive(loop_file, ["ControlLoop::cycle(", "SimCoSimulation::before_cycle",
                                    "SimCoSimulation::after_cycle"])
        sim_ir = inc["SimCoSimulation::before_cycle"] + inc["SimCoSimulation::after_cycle"]
        res["loop_per_cycle"] = {"total": loop_ir / cycles, "control_cycle": inc["ControlLoop::cycle("] / cycles,
                                 "simulated_rig": sim_ir / cycles,
                                 "rest": (loop_ir - inc["ControlLoop::cycle("] - sim_ir) / cycles}
        lp = res["loop_per_cycle"]
        print(f"\ninstructions per loop cycle (callgrind, `--sim --duration 10`, DDS on, {cycles} cycles):")
        print(f"  loop thread {lp['total']:8.0f}: control cycle {lp['control_cycle']:.0f}, simulated rig "
              f"{lp['simulated_rig']:.0f}, scheduler/start-up/rest {lp['rest']:.0f}")
        # b. The io thread per second, real time.
        rep = os.path.join(tmp, "real.json")
        dur = 5
        roles = callgrind(base + ["--time", "real", "--duration", str(dur), "--report", rep], tmp, "real")
        r = json.load(open(rep))
        wall = r.get("wall_s", dur)
        io_file, io_ir = roles.get("io", (None, 0))
        wakes = r.get("io_thread", {}).get("wakeups")
        inc = inclusive(io_file, ["dds_write", "DdsBridge::publish_telemetry", "DdsBridge::publish_status",
                                  "DdsBridge::take_commands", "IoWorker::drain_once"]) if io_file else {}
        loop_file, loop_ir = roles["loop"]
        res["io_per_s"] = {"total": io_ir / wall, "wakeups": wakes, "per_wakeup": io_ir / wakes if wakes else None,
                           "publish_telemetry": inc.get("DdsBridge::publish_telemetry", 0) / wall,
                           "publish_status": inc.get("DdsBridge::publish_status", 0) / wall,
                           "take_commands": inc.get("DdsBridge::take_commands", 0) / wall}
        res["loop_real_per_cycle"] = loop_ir / max(1, r["loop"]["cycles"])
        io = res["io_per_s"]
        print(f"\ninstructions per second, real time under callgrind ({dur} s, DDS on):")
        print(f"  io thread {io['total']:10.0f}/s: Telemetry publish {io['publish_telemetry']:.0f}, Status publish "
              f"{io['publish_status']:.0f}, command take {io['take_commands']:.0f}"
              + (f"; {io['per_wakeup']:.0f} per wake-up ({wakes} wake-ups)" if wakes else ""))
        print(f"  loop thread {res['loop_real_per_cycle']:.0f} per cycle ({r['loop']['cycles']} cycles, "
              f"{r['loop']['overruns']} overruns under valgrind)")

    if not a.no_wakeups:
        d = a.duration
        rows = per_thread(base + ["--time", "real", "--duration", f"{d:g}"], d)
        res["threads"] = {k: {"cpu_pct": v[0], "wakeups_per_s": v[1]} for k, v in rows.items()}
        print(f"\nper thread, real time without valgrind (`--sim --time real --duration {d:g}`, DDS on; "
              f"sampled from /proc over the middle {d - 3:g} s):")
        print(f"  {'thread':14} {'wake-ups/s':>10} {'CPU %':>7}")
        quiet = {k: v for k, v in rows.items() if v[1] < 1.0 and v[0] < 0.01}
        for k, v in sorted(rows.items(), key=lambda kv: -kv[1][0]):
            if k not in quiet:
                print(f"  {k:14} {v[1]:10.1f} {v[0]:7.3f}")
        if quiet:
            print(f"  {'the other ' + str(len(quiet)):14} {sum(v[1] for v in quiet.values()):10.1f} "
                  f"{sum(v[0] for v in quiet.values()):7.3f}   ({', '.join(sorted(quiet))})")
        print(f"  {'all':14} {sum(v[1] for v in rows.values()):10.1f} {sum(v[0] for v in rows.values()):7.3f}")
        if shutil.which("cyclictest"):
            ct = per_thread(["cyclictest", "-p", "80", "-i", "1000", "-D", f"{int(d)}", "-m", "-q", "-t", "1"], d)
            cpu = sum(v[0] for v in ct.values())
            wk = sum(v[1] for v in ct.values())
            res["cyclictest"] = {"cpu_pct": cpu, "wakeups_per_s": wk, "us_per_wakeup": cpu * 1e4 / wk if wk else None}
            print(f"  floor: cyclictest -p 80 -i 1000 (all its threads), same machine, just after: CPU {cpu:.3f} % "
                  f"for {wk:.0f} wake-ups/s = {cpu * 1e4 / wk:.1f} us of CPU per wake-up (kernel: timer, switch, idle)")
            loop = rows.get("spray-loop")
            if loop and wk:
                print(f"  spray-loop: {loop[0] * 1e4 / loop[1]:.1f} us per wake-up; spray-io: "
                      + (f"{rows['spray-io'][0] * 1e4 / rows['spray-io'][1]:.1f} us per wake-up"
                         if rows.get("spray-io") and rows["spray-io"][1] else "-"))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
