#!/usr/bin/python3
"""The systemd notify protocol with the real daemon: this script plays systemd.

It binds a unix datagram socket, starts spray-rigd --sim --time real with NOTIFY_SOCKET,
WATCHDOG_USEC and WATCHDOG_PID in its environment, and --sim-stall-loop AT:FOR so the loop
thread hangs. It checks READY=1, WATCHDOG=1 pings before the stall, none in the middle of it,
pings again after, STOPPING=1 at the end, and that every datagram came from the daemon's pid.

sd_watchdog_enabled() honours WATCHDOG_USEC only when WATCHDOG_PID is unset or equals getpid():
the daemon is started through `sh -c 'WATCHDOG_PID=$$ exec ...'` so the variable holds the pid
the daemon runs as. --case wrong-pid sets another pid and expects no ping at all.

Times are relative to READY=1 (sent right after the loop's first cycle, so loop t ~ 0). The
margins around the stall are generous: the assertions are about behaviour, not latency.
"""
import argparse
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time

WATCHDOG_USEC = 200_000  # pings every 100 ms while the loop is alive


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def run(daemon, config, duration, stall, watchdog_pid):
    tmp = tempfile.mkdtemp(prefix="spray-notify-")
    path = os.path.join(tmp, "notify.sock")
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind(path)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_PASSCRED, 1)  # sender pid on each datagram
    env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC=str(WATCHDOG_USEC))
    env.pop("WATCHDOG_PID", None)
    pid_assign = "WATCHDOG_PID=$$" if watchdog_pid == "self" else f"WATCHDOG_PID={watchdog_pid}"
    cmd = [daemon, "--config", config, "--sim", "--time", "real", "--duration", str(duration),
           "--quiet"]
    if stall:
        cmd += ["--sim-stall-loop", stall]
    shell = f'{pid_assign}; export WATCHDOG_PID; exec "$@"'
    print("running:", " ".join(cmd), f"({pid_assign}, WATCHDOG_USEC={WATCHDOG_USEC})")
    t_start = time.monotonic()
    proc = subprocess.Popen(["/bin/sh", "-c", shell, "sh"] + cmd, env=env)
    messages = []  # (t_monotonic, sender_pid, text)
    deadline = t_start + duration + 30
    sock.settimeout(0.05)
    ucred = struct.calcsize("3i")
    while True:
        try:
            data, anc, _, _ = sock.recvmsg(4096, socket.CMSG_SPACE(ucred))
        except socket.timeout:
            if proc.poll() is not None:
                break
            if time.monotonic() > deadline:
                proc.kill()
                fail("daemon did not finish in time")
            continue
        t = time.monotonic()
        pid = -1
        for level, kind, payload in anc:
            if level == socket.SOL_SOCKET and kind == socket.SCM_CREDENTIALS:
                pid = struct.unpack("3i", payload[:ucred])[0]
        for line in data.decode(errors="replace").split("\n"):
            if line:
                messages.append((t, pid, line))
    rc = proc.wait()
    sock.close()
    os.unlink(path)
    os.rmdir(tmp)
    return rc, proc.pid, messages


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--daemon", required=True)
    ap.add_argument("--config", required=True)
    ap.add_argument("--case", choices=["stall", "wrong-pid"], default="stall")
    a = ap.parse_args()

    if a.case == "wrong-pid":
        rc, pid, msgs = run(a.daemon, a.config, 2, None, "1")
    else:
        rc, pid, msgs = run(a.daemon, a.config, 9, "3:3", "self")
    if rc != 0:
        fail(f"daemon exit status {rc}")
    texts = [m for _, _, m in msgs]
    others = sorted({m.split("=")[0] for m in texts} - {"READY", "WATCHDOG", "STOPPING"})
    print(f"{len(msgs)} notifications; kinds besides READY/WATCHDOG/STOPPING: {others or 'none'}")
    strangers = {p for _, p, _ in msgs if p != pid}
    if strangers:
        fail(f"notifications from pid(s) {strangers}, daemon is {pid}")
    if texts.count("READY=1") != 1:
        fail(f"READY=1 sent {texts.count('READY=1')} times")
    if texts.count("STOPPING=1") != 1:
        fail(f"STOPPING=1 sent {texts.count('STOPPING=1')} times")
    t_ready = next(t for t, _, m in msgs if m == "READY=1")
    t_stop = next(t for t, _, m in msgs if m == "STOPPING=1")
    pings = [t - t_ready for t, _, m in msgs if m == "WATCHDOG=1"]
    i_ready = texts.index("READY=1")
    if texts.index("STOPPING=1") != max(i for i, m in enumerate(texts)
                                        if m in ("READY=1", "WATCHDOG=1", "STOPPING=1")):
        fail("STOPPING=1 is not the last of READY/WATCHDOG/STOPPING")
    if any(m == "WATCHDOG=1" for m in texts[:i_ready]):
        fail("WATCHDOG=1 before READY=1")
    print(f"READY=1 at +0 s, STOPPING=1 at +{t_stop - t_ready:.3f} s, {len(pings)} WATCHDOG=1 pings")

    if a.case == "wrong-pid":
        if pings:
            fail(f"{len(pings)} pings although WATCHDOG_PID names another process")
        print("PASS: WATCHDOG_PID of another process: no pings, READY and STOPPING sent")
        return

    def in_window(lo, hi):
        return [p for p in pings if lo <= p <= hi]
    before, during, after = in_window(0.5, 2.5), in_window(3.4, 5.6), in_window(6.5, 8.5)
    gaps = sorted(((b - a_, a_) for a_, b in zip(pings, pings[1:])), reverse=True)
    if gaps:
        g, at = gaps[0]
        print(f"pings: {len(before)} in [0.5, 2.5] s, {len(during)} in [3.4, 5.6] s (stall 3-6 s), "
              f"{len(after)} in [6.5, 8.5] s; longest gap {g:.3f} s from +{at:.3f} s; "
              f"longest gap elsewhere {gaps[1][0] if len(gaps) > 1 else 0:.3f} s")
    if len(before) < 5:
        fail(f"only {len(before)} pings while the loop ran before the stall (expect ~20)")
    if during:
        fail(f"pings while the loop was stalled: {['%.3f' % p for p in during]}")
    if len(after) < 5:
        fail(f"only {len(after)} pings after the stall (expect ~20): the feeder did not resume")
    print("PASS: READY, pings, no pings while stalled, pings again, STOPPING")


if __name__ == "__main__":
    main()
