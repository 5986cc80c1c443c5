#!/usr/bin/env python3
"""Rig A: paper 002's sliding-mode laws as published vs the shipped default, side by side.

Runs spray-rigd in simulated time on the step scenario for paper smc1, paper smc2
(config/rig-a-paper.toml) and the tuned default smc2 (config/rig-a.toml), and prints the
benchmark figures (benchmarks.md) per step, then the field pass with the default (dose error,
on-rate distance, wall time and realtime factor: printed, not asserted).

  tools/reports/rig_a_paper_vs_tuned.py [--rigd BUILD/daemon/spray-rigd] [--json out.json]
"""
import argparse
import json

from spray_reports import add_rigd_argument, check_rigd, fmt, run_rigd
RUNS = [  # (label, config, controller)
    ("paper smc1", "config/rig-a-paper.toml", "smc1"),
    ("paper smc2", "config/rig-a-paper.toml", "smc2"),
    ("tuned smc2", "config/rig-a.toml", "smc2"),
]
STEP = "config/scenarios/step-rig-a.toml"
FIELD = "config/scenarios/field-pass.toml"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--json", help="also write all reports here")
    a = ap.parse_args()
    check_rigd(a.rigd)

    reports = {label: run_rigd(a.rigd, cfg, STEP, ctl) for label, cfg, ctl in RUNS}
    labels = [r[0] for r in RUNS]
    w = 24
    print("Rig A step scenario 2-4-3-5-2 bar (simulated time, true pressure; benchmarks.md)")
    print(f"{'step':<16}" + "".join(f"{l:>{w}}" for l in labels))
    print(f"{'':<16}" + "".join(f"{'settle s / OS % / SSE %':>{w}}" for _ in labels))
    steps = reports[labels[0]]["control"]["steps"]
    for i, st in enumerate(steps):
        row = f"{st['from_bar']:.0f}->{st['to_bar']:.0f} bar t={st['t_s']:4.1f}"
        for l in labels:
            s = reports[l]["control"]["steps"][i]
            cell = (f"{fmt(s['settling_s'], '.3f')} / {s['overshoot_pct']:.1f} / "
                    f"{s['steady_state_error_pct']:.2f}")
            row += f"{cell:>{w}}"
        print(f"{row:<16}")
    for key, name in (("iae_bar_s", "IAE bar·s"), ("l2_bar", "L2 bar")):
        print(f"{name:<16}" + "".join(f"{reports[l]['control'][key]:>{w}.3f}" for l in labels))
    print("\nThe paper's u_d = 4 V gives u_d/K_m = 2.34 V < c0 = 2.72 V: the switching term cannot")
    print("overcome the dead zone (002 §4), the valve stops in a band of x̂ around x̂_d, and both")
    print("paper laws keep an offset of a few per cent (rigs.md) - reproduced above, not hidden.")

    field = run_rigd(a.rigd, "config/rig-a.toml", FIELD, None)
    c = field["control"]
    print("\nField pass, tuned default (200 L/ha, 40 s of simulated time)")
    print(f"  dose error {c['dose_error_pct']:+.2f} % (target within ±2 %), on-rate distance "
          f"{c['on_rate_distance_pct']:.1f} % (target >= 90 %), IAE {c['iae_bar_s']:.3f} bar·s")
    print(f"  wall time {field['wall_s']:.3f} s, realtime factor x{field['realtime_factor']:.0f}")
    if a.json:
        reports["field-pass tuned smc2"] = field
        with open(a.json, "w") as f:
            json.dump(reports, f, indent=2)


if __name__ == "__main__":
    main()
