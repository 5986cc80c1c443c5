#!/usr/bin/python3
"""Two-process DDS test: start a publisher (spray-rigd or dds_fake_daemon), then run
spray-telemetry against it as a separate process and check one behaviour.

  dds_two_process_test.py --check rate|late|accept|reject --telemetry PATH -- DAEMON ARGS...

rate:   spray-telemetry --stats --csv --duration 4 sees telemetry keep arriving, in loop-time
        order, at the configured rate (by loop time +- 5 %, by arrival +- 10 %); the largest gaps
        are printed, not asserted (timing figures belong to PERFORMANCE.md).
late:   --status-once started 3 s after the daemon gets the current Status (late joiner).
accept: --send target-rate 250 is accepted (exit 0) and a following Status shows target 250.
reject: --send target-rate 5000 is rejected (exit 3) with a reason naming the value.
sections64: (a daemon with 64 sections) --send sections 0x8000000000000001 is accepted and the
        Telemetry recorded after it carries that 64-bit mask as commanded to the section node.
"""
import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

LOOPBACK_URI = ("<General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
                "<AllowMulticast>false</AllowMulticast></General><Discovery>"
                "<ParticipantIndex>auto</ParticipantIndex>"
                "<MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
                "<Peers><Peer address='127.0.0.1'/></Peers></Discovery>")


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


def rt_prefix():
    """Receiver (and test-double publisher) at SCHED_FIFO 10 when root: on a loaded 2-core host
    a normal process is descheduled for 100+ ms, which is the scheduler, not DDS, talking.
    SPRAY_DDS_TEST_CHRT=0 turns it off."""
    if os.environ.get("SPRAY_DDS_TEST_CHRT", "1") == "0" or os.geteuid() != 0:
        return []
    chrt = shutil.which("chrt")
    return [chrt, "-f", "10"] if chrt else []


def run_tool(tool, args, timeout):
    cmd = rt_prefix() + [tool] + args
    print("$ " + " ".join(cmd), flush=True)
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    sys.stdout.write(p.stdout)
    sys.stderr.write(p.stderr)
    return p


def status_once(tool, timeout_s=5):
    p = run_tool(tool, ["--status-once", "--timeout", str(timeout_s)], timeout_s + 10)
    if p.returncode != 0:
        fail(f"--status-once exited {p.returncode}")
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError as e:
        fail(f"--status-once printed no JSON: {e}")


def record_csv(tool, name, extra_args, duration_s):
    """spray-telemetry --csv for duration_s (plus extra_args); returns (process, CSV rows)."""
    csv_path = f"/tmp/spray-dds-{name}-{os.getpid()}.csv"
    try:
        p = run_tool(tool, extra_args + ["--csv", csv_path, "--duration", str(duration_s), "--quiet"],
                     20)
        if p.returncode != 0:
            fail(f"spray-telemetry {' '.join(extra_args + ['--csv'])} exited {p.returncode}")
        with open(csv_path) as f:
            return p, [line.rstrip("\n").split(",") for line in f]
    finally:
        if os.path.exists(csv_path):
            os.remove(csv_path)


def check_rate(tool, daemon, a):
    """Behaviour, not a latency target: Telemetry keeps arriving, in loop-time order, at the
    configured rate. The largest gaps are printed as figures; a pass/fail bound on them would
    measure the shared host (a VM stall delays the publisher's loop itself), so the telemetry
    figures belong to PERFORMANCE.md (tools/perf/make-performance.sh), not to this test."""
    time.sleep(1.0)  # daemon start-up
    p, rows = record_csv(tool, "rate", ["--stats"], 4)
    stats = dict(kv.split("=", 1) for kv in p.stdout.split() if "=" in kv)
    try:
        received, rate = int(stats["received"]), float(stats["mean_rate_hz"])
    except (KeyError, ValueError):
        fail("no stats line")
    expected_min = int(0.75 * a.rate_hz * 4)  # allow discovery time at the start
    if received < expected_min:
        fail(f"received {received} samples in 4 s, expected >= {expected_min}")
    col = rows[0].index("t_s")
    t = [float(r[col]) for r in rows[1:]]
    if len(t) != received:
        fail(f"--csv has {len(t)} rows, --stats counted {received} samples")
    back = [i for i in range(1, len(t)) if t[i] <= t[i - 1]]
    if back:
        fail(f"{len(back)} samples not after the one before in loop time, first at row {back[0] + 1}"
             f" (t_s {t[back[0] - 1]} then {t[back[0]]})")
    loop_rate = (len(t) - 1) / (t[-1] - t[0])
    loop_gap_ms = 1e3 * max(b - a_ for a_, b in zip(t, t[1:]))
    # The loop time shows what the daemon published (its period grid); a few samples fewer only
    # after a stall of the loop. Arrival rate: loose, as the receiver shares the host.
    if abs(loop_rate - a.rate_hz) > 0.05 * a.rate_hz:
        fail(f"rate by loop time {loop_rate:.2f} Hz, expected {a.rate_hz} Hz +- 5 %")
    if abs(rate - a.rate_hz) > 0.10 * a.rate_hz:
        fail(f"rate by arrival {rate} Hz, expected {a.rate_hz} Hz +- 10 %")
    print(f"ok: {received} samples in loop-time order, {loop_rate:.2f} Hz by loop time, {rate} Hz "
          f"by arrival; figures (not asserted): largest arrival gap {stats.get('max_gap_ms')} ms, "
          f"publisher's largest gap {stats.get('max_source_gap_ms')} ms, largest loop-time step "
          f"{loop_gap_ms:.2f} ms, largest transport latency {stats.get('max_latency_ms')} ms",
          flush=True)
    return True  # let the daemon finish by itself


def check_late(tool, daemon, a):
    time.sleep(3.0)
    if daemon.poll() is not None:
        fail(f"daemon exited early ({daemon.returncode})")
    s = status_once(tool)
    for key in ("rig_id", "state", "loop", "operating_point", "last_command", "faults"):
        if key not in s:
            fail(f"Status JSON has no '{key}'")
    if not s["rig_id"]:
        fail("Status has an empty rig_id")
    if s["loop"]["cycles"] <= 0:
        fail("Status shows no loop cycles after 3 s")
    print(f"ok: late joiner got Status of {s['rig_id']} in state {s['state']}", flush=True)
    return True


def check_accept(tool, daemon, a):
    time.sleep(1.5)
    p = run_tool(tool, ["--send", "target-rate", "250", "--timeout", "5"], 20)
    if p.returncode != 0 or not p.stdout.startswith("accepted"):
        fail(f"--send target-rate 250: exit {p.returncode}, expected 0 and 'accepted'")
    deadline = time.monotonic() + 3
    while True:
        s = status_once(tool)
        target = s["operating_point"]["target_rate_lpha"]
        if abs(target - 250) < 1e-9:
            break
        if time.monotonic() > deadline:
            fail(f"Status after the accepted command shows target {target}, expected 250")
        time.sleep(0.3)
    print("ok: target-rate 250 accepted and shown in Status", flush=True)
    return False


def check_reject(tool, daemon, a):
    time.sleep(1.5)
    p = run_tool(tool, ["--send", "target-rate", "5000", "--timeout", "5"], 20)
    if p.returncode != 3 or not p.stdout.startswith("rejected"):
        fail(f"--send target-rate 5000: exit {p.returncode}, expected 3 and 'rejected'")
    m = re.search(r'reason="([^"]*)"', p.stdout)
    if not m or "5000" not in m.group(1):
        fail("rejection reason does not name the value 5000")
    s = status_once(tool)
    if abs(s["operating_point"]["target_rate_lpha"] - 5000) < 1e-9:
        fail("rejected target 5000 shows up in Status")
    print(f"ok: rejected with reason '{m.group(1)}'", flush=True)
    return False


def check_sections64(tool, daemon, a):
    time.sleep(1.5)
    mask = 0x8000000000000001  # sections 1 and 64: both ends of the 8-byte mask
    p = run_tool(tool, ["--send", "sections", hex(mask), "--timeout", "5"], 20)
    if p.returncode != 0 or not p.stdout.startswith("accepted"):
        fail(f"--send sections {hex(mask)}: exit {p.returncode}, expected 0 and 'accepted'")
    time.sleep(1.0)  # the section schedule's bounded lead (section_compensation.max_lead_s)
    _, rows = record_csv(tool, "sections64", [], 1.5)
    if len(rows) < 3:
        fail(f"{len(rows) - 1} Telemetry rows recorded in 1.5 s")
    col = rows[0].index("sections_cmd")
    seen = {int(r[col]) for r in rows[1:]}
    if seen != {mask}:
        fail(f"Telemetry sections_cmd {sorted(hex(x) for x in seen)}, expected only {hex(mask)}")
    print(f"ok: sections {hex(mask)} accepted; {len(rows) - 1} Telemetry rows carry it", flush=True)
    return False


CHECKS = {"sections64": check_sections64, "rate": check_rate, "late": check_late, "accept": check_accept, "reject": check_reject}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", required=True, choices=sorted(CHECKS))
    ap.add_argument("--telemetry", required=True, help="path of spray-telemetry")
    ap.add_argument("--rate-hz", type=float, default=100.0)
    ap.add_argument("daemon", nargs=argparse.REMAINDER, help="-- DAEMON ARGS...")
    a = ap.parse_args()
    daemon_cmd = a.daemon[1:] if a.daemon[:1] == ["--"] else a.daemon
    if not daemon_cmd:
        ap.error("no daemon command after --")
    os.environ.setdefault("CYCLONEDDS_URI", LOOPBACK_URI)

    if os.path.basename(daemon_cmd[0]) == "dds_fake_daemon":
        daemon_cmd = rt_prefix() + daemon_cmd  # the real daemon sets its own priorities
    print("$ " + " ".join(daemon_cmd), flush=True)
    daemon = subprocess.Popen(daemon_cmd)
    try:
        wait_for_exit = CHECKS[a.check](a.telemetry, daemon, a)
        if wait_for_exit:
            rc = daemon.wait(timeout=30)
            if rc != 0:
                fail(f"daemon exited {rc}")
    finally:
        if daemon.poll() is None:
            daemon.send_signal(signal.SIGTERM)
            try:
                daemon.wait(timeout=10)
            except subprocess.TimeoutExpired:
                daemon.kill()
                daemon.wait()
    print("PASS", flush=True)


if __name__ == "__main__":
    main()
