#!/usr/bin/python3
"""A Fast DDS subscriber against a real spray-rigd (Cyclone DDS) on loopback.

  fastdds_interop_test.py --subscriber BIN --profile XML --daemon BIN --source-dir DIR

Starts fastdds-spray-subscriber, then `spray-rigd --sim --time real` (rate-change scenario, 8 s)
with DDS on "lo" in a domain and under a rig id of its own, so no other DDS process on the host
can mix in. Then checks:
  * every Telemetry sample the Fast DDS side received equals the daemon's --telemetry-csv row of
    the same cycle (matched by t_ns; compared at the CSV's precision, 6 significant digits);
  * the samples came at the published rate: the count over the received span, from the samples'
    t_ns and from their arrival times, within 10 % of loop.telemetry_rate_hz (figures printed);
  * Status arrived, the final one (state "stopped") carries the loop counters of --report, and
    Status samples agree with the telemetry of their cycle.
"""
import argparse
import bisect
import csv
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

RATE_HZ = 100.0         # config/rig-a.toml loop.telemetry_rate_hz
DURATION_S = 8
RATE_TOLERANCE = 0.10   # loose on purpose: the host is shared; the figure is printed


def fail(msg):
    print(f"FAIL: {msg}", flush=True)
    sys.exit(1)


def rt_prefix():
    """The receiver at SCHED_FIFO 10 when root, as the Cyclone DDS tests do (tests/dds): on a
    loaded 2-core host a normal process can be descheduled for 100+ ms. SPRAY_DDS_TEST_CHRT=0
    turns it off."""
    if os.environ.get("SPRAY_DDS_TEST_CHRT", "1") == "0" or os.geteuid() != 0:
        return []
    chrt = shutil.which("chrt")
    return [chrt, "-f", "10"] if chrt else []


def same_at_csv_precision(value, text):
    """The daemon writes doubles with {:.6g}; printf's %.6g rounds the same way."""
    return float("%.6g" % value) == float(text)


def load_daemon_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        fail(f"{path}: the daemon wrote no telemetry rows")
    # t_s is (t_ns - t_ns of the first sample) * 1e-9 with 6 decimals: microseconds.
    return [(round(float(r["t_s"]) * 1e6), r) for r in rows]


def on_rows(samples_ns, keys, offset_ns):
    """How many of samples_ns, shifted by offset_ns, fall on a CSV time (to 1 us)."""
    n = 0
    for t in samples_ns:
        us = round((t - offset_ns) / 1000)
        n += us in keys or (us - 1) in keys or (us + 1) in keys
    return n


def find_offset(dds_t_ns, csv_us):
    """The CSV counts time from the daemon's first sample; the DDS samples carry the loop clock.
    Find the one constant offset that puts the received samples onto CSV rows: try the offset
    that maps the first received sample onto each CSV row, keep the one most samples agree with
    (to 1 us, the CSV's resolution). The values are not used to choose it."""
    keys = set(csv_us)
    probe = dds_t_ns[:: max(1, len(dds_t_ns) // 50)]  # 50 samples are plenty to rank offsets
    scored = sorted(((on_rows(probe, keys, dds_t_ns[0] - us * 1000), dds_t_ns[0] - us * 1000)
                     for us in csv_us), reverse=True)
    best = scored[0][1]
    runner_up = scored[1][0] if len(scored) > 1 else 0
    return best, on_rows(dds_t_ns, keys, best), runner_up, len(probe)


def nearest_row(csv_us, csv_rows, us):
    i = bisect.bisect_left(csv_us, us)
    best = None
    for j in (i - 1, i, i + 1):
        if 0 <= j < len(csv_us) and abs(csv_us[j] - us) <= 1:
            if best is None or abs(csv_us[j] - us) < abs(csv_us[best] - us):
                best = j
    return None if best is None else csv_rows[best]


DOUBLE_COLUMNS = ["p_raw_bar", "p_filt_bar", "p_set_bar", "p_true_bar", "speed_mps",
                  "speed_filt_mps", "target_rate_lpha", "applied_rate_lpha", "valve_cmd_v",
                  "observer_x_deg", "observer_xd_deg", "measured_x_deg"]
# received column -> daemon CSV column, compared exactly
INT_COLUMNS = {"sections_cmd_mask": "sections_cmd", "sections_fb_mask": "sections_fb",
               "active_faults": "faults", "state": "state"}


def check_telemetry(received, daemon_csv):
    csv_pairs = load_daemon_csv(daemon_csv)
    csv_us = [us for us, _ in csv_pairs]
    csv_rows = [r for _, r in csv_pairs]
    t_ns = [int(r["t_ns"]) for r in received]
    offset, n_hit, runner_up, n_probe = find_offset(t_ns, csv_us)
    print(f"clock offset {offset} ns: {n_hit}/{len(t_ns)} received samples fall on a CSV row "
          f"(next-best offset: {runner_up}/{n_probe} of the probe)", flush=True)
    mismatches = []
    unmatched = 0
    for r in received:
        row = nearest_row(csv_us, csv_rows, round((int(r["t_ns"]) - offset) / 1000))
        if row is None:
            unmatched += 1
            continue
        for c in DOUBLE_COLUMNS:
            if not same_at_csv_precision(float(r[c]), row[c]):
                mismatches.append(f"t={row['t_s']} {c}: DDS {r[c]} vs CSV {row[c]}")
        for c, dc in INT_COLUMNS.items():
            if int(r[c]) != int(row[dc]):
                mismatches.append(f"t={row['t_s']} {c}: DDS {r[c]} vs CSV {row[dc]}")
        if r["controller"] != row["controller"]:
            mismatches.append(f"t={row['t_s']} controller: DDS {r['controller']} vs CSV "
                              f"{row['controller']}")
    if unmatched:
        fail(f"{unmatched} of {len(received)} received samples have no CSV row at their t_ns")
    if mismatches:
        fail(f"{len(mismatches)} values differ from the daemon's CSV, e.g.:\n  " +
             "\n  ".join(mismatches[:10]))
    n_values = len(received) * (len(DOUBLE_COLUMNS) + len(INT_COLUMNS) + 1)
    print(f"ok: all {len(received)} received Telemetry samples equal their CSV rows "
          f"({n_values} values; the CSV has {len(csv_rows)} rows)", flush=True)
    return offset, {int(r["t_ns"]) - offset: r for r in received}, csv_us


def check_rate(received, offset, csv_us):
    n = len(received)
    if n < 2:
        fail(f"only {n} Telemetry samples received")
    t = [int(r["t_ns"]) for r in received]
    a = [int(r["arrival_ns"]) for r in received]
    span_t = (t[-1] - t[0]) * 1e-9
    span_a = (a[-1] - a[0]) * 1e-9
    rate_t = (n - 1) / span_t
    rate_a = (n - 1) / span_a
    # What the daemon produced over the same span: its CSV rows (it writes every sample).
    lo, hi = round((t[0] - offset) / 1000) - 1, round((t[-1] - offset) / 1000) + 1
    produced = bisect.bisect_right(csv_us, hi) - bisect.bisect_left(csv_us, lo)
    print(f"rate: {n} samples over {span_t:.3f} s of loop time = {rate_t:.2f} Hz; over "
          f"{span_a:.3f} s of arrival time = {rate_a:.2f} Hz; received {n} of the {produced} "
          f"samples the daemon produced in that span ({100.0 * n / produced:.1f} %)", flush=True)
    if span_t < 0.5 * DURATION_S:
        fail(f"received only {span_t:.1f} s of a {DURATION_S} s run")
    for name, rate in (("loop time", rate_t), ("arrival", rate_a)):
        if abs(rate - RATE_HZ) > RATE_TOLERANCE * RATE_HZ:
            fail(f"rate by {name} {rate:.2f} Hz, expected {RATE_HZ} Hz +- "
                 f"{100 * RATE_TOLERANCE:.0f} %")


def check_status(statuses, report, rig_id, telemetry_by_rel_ns, offset):
    if not statuses:
        fail("no Status received")
    for s in statuses:
        if s["rig_id"] != rig_id:
            fail(f"Status of rig {s['rig_id']!r}")
        if not s["version"] or not s["config_identity"]:
            fail(f"Status without version or config identity: {s}")
        names = [f["name"] for f in s["faults"][: s["fault_count"]]]
        if not names or not all(names):
            fail(f"Status fault table has empty names: {names}")
    final = [s for s in statuses if s["state_name"] == "stopped"]
    if not final:
        fail(f"the daemon's final Status (state 'stopped') did not arrive; got "
             f"{len(statuses)} Status samples, last state {statuses[-1]['state_name']!r}")
    f = final[-1]
    loop = report["loop"]
    for key, rkey in (("cycles", "cycles"), ("overruns", "overruns"),
                      ("loop_heap_allocations", "heap_allocations")):
        if f[key] != loop[rkey]:
            fail(f"final Status {key} = {f[key]}, report loop.{rkey} = {loop[rkey]}")
    counts = report["supervisor"]["fault_counts"]
    for e in f["faults"][: f["fault_count"]]:
        if e["name"] in counts and e["count"] != counts[e["name"]]:
            fail(f"final Status fault {e['name']} count {e['count']}, report {counts[e['name']]}")
    if f["transitions"] != report["supervisor"]["transitions"]:
        fail(f"final Status transitions {f['transitions']}, report "
             f"{report['supervisor']['transitions']}")
    # Status of a cycle that also produced a telemetry sample: the same operating point.
    same_cycle = 0
    for s in statuses:
        t = telemetry_by_rel_ns.get(s["t_ns"] - offset)
        if t is None or s["state_name"] == "stopped":
            continue
        same_cycle += 1
        for key in ("p_set_bar", "target_rate_lpha"):
            if s[key] != float(t[key]):
                fail(f"Status {key} {s[key]} != Telemetry {t[key]} of the same cycle")
        if s["active_faults"] != int(t["active_faults"]) or s["state"] != int(t["state"]) or \
                s["controller"] != t["controller"]:
            fail(f"Status and Telemetry of cycle t_ns={s['t_ns']} disagree on state/faults/law")
    # The return valve's delays, the Status' last members: as the report has them.
    for d in ("lower", "raise"):
        r = report["section_valves"]["return_delay"][d]
        if f[f"return_delay_{d}_identified_s"] != r["identified_s"] or \
                f[f"return_delay_{d}_samples"] != r["samples"] or f[f"return_delay_{d}_s"] != r["learnt_s"]:
            fail(f"final Status return valve {d} delay {f[f'return_delay_{d}_s']} "
                 f"({f[f'return_delay_{d}_samples']}, identified {f[f'return_delay_{d}_identified_s']}), "
                 f"report {r}")
    rates = sorted({s["target_rate_lpha"] for s in statuses})
    print(f"ok: {len(statuses)} Status samples; final one: cycles {f['cycles']}, overruns "
          f"{f['overruns']}, loop allocations {f['loop_heap_allocations']}, transitions "
          f"{f['transitions']} = --report; {same_cycle} on a telemetry cycle agree with it; "
          f"target rates seen {rates}; setpoint_status {f['setpoint_status']}, hold speed "
          f"[{f['hold_speed_min_mps']}, {f['hold_speed_max_mps']}]; return valve delays identified "
          f"{f['return_delay_lower_identified_s']} / {f['return_delay_raise_identified_s']} s = --report", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--subscriber", required=True)
    ap.add_argument("--profile", required=True)
    ap.add_argument("--daemon", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--keep", help="copy the run's files to this directory")
    a = ap.parse_args()

    domain = random.randint(100, 199)  # away from domain 0 and from other runs on this host
    rig_id = f"fastdds-{os.getpid()}"
    tmp = tempfile.mkdtemp(prefix="spray-fastdds-")
    files = {k: os.path.join(tmp, v) for k, v in (
        ("ready", "ready"), ("rx_t", "fastdds-telemetry.csv"), ("rx_s", "fastdds-status.jsonl"),
        ("csv", "daemon-telemetry.csv"), ("report", "daemon-report.json"))}
    sub_cmd = rt_prefix() + [
        a.subscriber, "--profile", a.profile, "--domain", str(domain), "--rig-id", rig_id,
        "--telemetry-out", files["rx_t"], "--status-out", files["rx_s"],
        "--ready-file", files["ready"], "--timeout", str(DURATION_S + 15)]
    print("$ " + " ".join(sub_cmd), flush=True)
    sub_env = dict(os.environ)
    if "ASAN_OPTIONS" in sub_env:
        # Under tools/sanitize.sh: Debian's libfastrtps 2.9.1 itself deletes a
        # StatisticsReaderImpl (64 B) as an RTPSReader (56 B) in delete_datareader, which ASan
        # reports as new-delete-type-mismatch. That one check is off for this process only;
        # the rest (leaks, UBSan) stays on.
        sub_env["ASAN_OPTIONS"] += ":new_delete_type_mismatch=0"
    sub = subprocess.Popen(sub_cmd, env=sub_env)
    deadline = time.monotonic() + 10
    while not os.path.exists(files["ready"]):
        if sub.poll() is not None:
            fail(f"subscriber exited {sub.returncode} before it was ready")
        if time.monotonic() > deadline:
            sub.kill()
            fail("subscriber not ready after 10 s")
        time.sleep(0.05)

    daemon_cmd = [
        a.daemon, "--config", os.path.join(a.source_dir, "config/rig-a.toml"), "--sim",
        "--time", "real", "--duration", str(DURATION_S),
        "--scenario", os.path.join(a.source_dir, "config/scenarios/rate-change.toml"),
        "--set", "dds.enabled=true", "--set", f"dds.domain={domain}",
        "--set", 'dds.interface="lo"', "--set", f'dds.rig_id="{rig_id}"',
        "--telemetry-csv", files["csv"], "--report", files["report"]]
    print("$ " + " ".join(daemon_cmd), flush=True)
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI", None)  # dds.interface = "lo" is what is under test
    d = subprocess.run(daemon_cmd, env=env, stdout=subprocess.DEVNULL, timeout=DURATION_S + 30)
    if d.returncode != 0:
        sub.kill()
        fail(f"spray-rigd exited {d.returncode}")
    try:
        sub_rc = sub.wait(timeout=20)
    except subprocess.TimeoutExpired:
        sub.kill()
        fail("subscriber did not finish")
    if a.keep:
        os.makedirs(a.keep, exist_ok=True)
        for p in files.values():
            if os.path.exists(p):
                shutil.copy(p, a.keep)
    if sub_rc != 0:
        fail(f"subscriber exited {sub_rc} (nothing received from spray-rigd?)")

    with open(files["rx_t"], newline="") as f:
        received = list(csv.DictReader(f))
    with open(files["rx_s"]) as f:
        statuses = [json.loads(line) for line in f if line.strip()]
    with open(files["report"]) as f:
        report = json.load(f)
    offset, by_rel, csv_us = check_telemetry(received, files["csv"])
    check_rate(received, offset, csv_us)
    check_status(statuses, report, rig_id, by_rel, offset)
    shutil.rmtree(tmp, ignore_errors=True)
    print("PASS", flush=True)


if __name__ == "__main__":
    main()
