#!/usr/bin/python3
"""The field job's 2.8 m/s switch-error tail across GNSS noise seeds, beside its floor.

Runs tools/field-job.sh (simulated time, ~10 s each) on noise seeds 1 (the default) to 5 and the
DGPS job, and prints for each run the figures with their targets (2.8 m/s switch p50/p95/max,
overlap and skip against floor + 0.3 pp, outside, zone transitions against 1.3 x their combined
floor), then the largest 2.8 m/s switch errors with the angle at which their line meets the
track and the floor that angle sets.

The angle: a straight covered edge that crosses several sections on one pass makes each section
switch in turn; two adjacent sections (pitch w apart) switching d apart along the track give
cot(theta) = d / w. A lateral position error e then moves the switch by e * cot(theta) along the
track, so the fix's own noise (sigma per axis, from the report) sets sigma * cot(theta) as the
1-sigma along-track floor of that switch, whatever the planner does with one fix.

  /usr/bin/python3 tools/reports/field_switch_tail.py [--seeds 1,2,3,4,5] [--no-dgps]
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import tempfile
import tomllib

from spray_reports import ROOT

RTK_JOB = "config/fields/demo/job.toml"
DGPS_JOB = "config/fields/demo/job-dgps.toml"


def run(job, seed, out_dir):
    env = dict(os.environ, JOB=job)
    args = ["bash", "tools/field-job.sh"] + (["--set", f"sim.seed={seed}"] if seed is not None else [])
    subprocess.run(args, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
    dst = os.path.join(out_dir, f"{os.path.basename(job)}-{seed}.json")
    shutil.copy(os.path.join(ROOT, "out/field-job.json"), dst)
    with open(dst) as f:
        return json.load(f)["field"]


def pitch_m(job):
    with open(os.path.join(ROOT, job), "rb") as f:
        w = tomllib.load(f)["boom"]["section_widths_m"]
    return w


def grazing(events, e, widths):
    """cot(theta) from the nearest adjacent section switching the same way on the same pass."""
    best = None
    for o in events:
        if abs(o["section"] - e["section"]) != 1 or o["on"] != e["on"] or o["speed_mps"] != e["speed_mps"]:
            continue
        if abs(o["t_s"] - e["t_s"]) > 40.0:
            continue
        if best is None or abs(o["t_s"] - e["t_s"]) < abs(best["t_s"] - e["t_s"]):
            best = o
    if best is None:
        return None
    a, b = sorted((e["section"], best["section"]))
    w = 0.5 * (widths[a - 1] + widths[b - 1])  # centre to centre
    d = math.hypot(best["x"] - e["x"], best["y"] - e["y"])
    along = math.sqrt(max(d * d - w * w, 0.0))
    return along / w


def figures_row(name, r):
    s = r["switch_error_m"].get("2.8", {})
    f = r["floor"]
    ok = lambda c: "" if c else " ✗"
    sw = (f"{s['p50']:.2f} / {s['p95']:.2f} / {s['max']:.2f}{ok(s['p95'] <= 0.25 and s['max'] <= 0.5)}"
          if s else "—")
    zones = ", ".join(f"{z['name']} {z['transition_m']:.2f}{ok(z['transition_m'] <= 1.3 * z['combined_floor_m'])}"
                      for z in r["zones"])
    return (f"| {name} | {sw} | {r['overlap_pct']:.2f}{ok(r['overlap_pct'] <= f['overlap_pct'] + 0.3)} | "
            f"{r['skip_pct']:.2f}{ok(r['skip_pct'] <= f['skip_pct'] + 0.3)} | "
            f"{r['outside_pct']:.3f}{ok(r['outside_pct'] <= 0.05)} | {zones} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--no-dgps", action="store_true")
    ap.add_argument("--tail", type=int, default=3, help="largest 2.8 m/s errors listed per run")
    a = ap.parse_args()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in [int(x) for x in a.seeds.split(",") if x]:
            runs.append((f"RTK seed {seed}", RTK_JOB, run(RTK_JOB, seed, tmp)))
        if not a.no_dgps:
            runs.append(("DGPS seed 1", DGPS_JOB, run(DGPS_JOB, None, tmp)))
    print("| run | switch at 2.8 m/s p50 / p95 / max, m | overlap % | skip % | outside % | "
          "zone transitions, m |\n|---|---|---|---|---|---|")
    for name, _, r in runs:
        print(figures_row(name, r))
    f0 = runs[0][2]
    print(f"\n(✗: over its target; floors: overlap {f0['floor']['overlap_pct']:.2f} %, skip "
          f"{f0['floor']['skip_pct']:.2f} %; zone transition targets 1.3 x combined: "
          + ", ".join(f"{z['name']} {1.3 * z['combined_floor_m']:.2f} m" for z in f0["zones"]) + ")")
    print("\nLargest 2.8 m/s switch errors, the angle their line meets the track at, and the floor "
          "(fix noise x cot angle, 1 sigma):")
    print("| run | section | on/off | t, s | x, y (local m) | error, m | angle | floor 1σ, m |\n"
          "|---|---|---|---|---|---|---|---|")
    for name, job, r in runs:
        widths = pitch_m(job)
        ev = [w for w in r["worst_switches"] if abs(w["speed_mps"] - 2.8) < 0.05]
        for e in ev[: a.tail]:
            cot = grazing(ev, e, widths)
            ang = f"{math.degrees(math.atan(1.0 / cot)):.1f}°" if cot else "—"
            fl = f"{r['gnss']['noise_m'] * cot:.2f}" if cot else "—"
            print(f"| {name} | {e['section']} | {'on' if e['on'] else 'off'} | {e['t_s']:.1f} | "
                  f"{e['x']:.1f}, {e['y']:.1f} | {e['error_m']:+.2f} | {ang} | {fl} |")


if __name__ == "__main__":
    main()
