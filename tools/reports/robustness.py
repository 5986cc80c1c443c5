#!/usr/bin/python3
"""Rig A robustness sweep (issue 8): the shipped default on a rig that differs from its model.

Every corner of delays +/-25 % (sim.rig_a.delay_up_s and delay_down_s together), dead zone
+/-15 % (c0_v and c1_v together) and K_m +/-15 %, each with the pump pulsation and the sensor noise
x1.5, through spray-rigd --set sim.rig_a.* overrides, on step-rig-a and field-pass (simulated
time). One row per corner: settling s / overshoot % / SSE % per step, and the field-pass dose
error. Targets: every step settles <= 1.5 s, overshoot <= 10 %, SSE <= 1 %, dose within +/-2 %.
The same sweep is tests/closed_loop_rig_a/rig_a_robustness_test.cpp.

  /usr/bin/python3 tools/reports/robustness.py [--rigd BUILD/daemon/spray-rigd] [--json out.json]
                                               [--config config/rig-a.toml] [--set KEY=VALUE ...]
"""
import argparse
import itertools
import json
import os
import tomllib

from spray_reports import ROOT, add_rigd_argument, check_rigd, fmt, run_rigd

STEP = "config/scenarios/step-rig-a.toml"
FIELD = "config/scenarios/field-pass.toml"
TARGETS = {"settling_s": 1.5, "overshoot_pct": 10.0, "sse_pct": 1.0, "dose_pct": 2.0}


def corners(rig_a):
    amps = "[" + ", ".join(f"{1.5 * a:.6g}" for a in rig_a["pulsation_amplitude_bar"]) + "]"
    noise = [f"sim.rig_a.pulsation_amplitude_bar={amps}",
             f"sim.rig_a.sensor_noise_sigma_bar={1.5 * rig_a['sensor_noise_sigma_bar']:.6g}"]
    yield "nominal (noise x1)", []
    for d, z, k in itertools.product((0.75, 1.25), (0.85, 1.15), (0.85, 1.15)):
        name = f"h {100 * (d - 1):+.0f}% dz {100 * (z - 1):+.0f}% Km {100 * (k - 1):+.0f}%"
        yield name, [f"sim.rig_a.delay_up_s={d * rig_a['delay_up_s']:.6g}",
                     f"sim.rig_a.delay_down_s={d * rig_a['delay_down_s']:.6g}",
                     f"sim.rig_a.c0_v={z * rig_a['c0_v']:.6g}",
                     f"sim.rig_a.c1_v={z * rig_a['c1_v']:.6g}",
                     f"sim.rig_a.k_m_deg_per_vs={k * rig_a['k_m_deg_per_vs']:.6g}"] + noise


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--config", default="config/rig-a.toml")
    ap.add_argument("--json", help="also write all reports here")
    ap.add_argument("--set", action="append", default=[], help="extra spray-rigd --set for every run")
    a = ap.parse_args()
    check_rigd(a.rigd)
    with open(os.path.join(ROOT, a.config), "rb") as f:
        rig_a = tomllib.load(f)["sim"]["rig_a"]

    print(f"Robustness sweep, {a.config}, step-rig-a and field-pass (simulated time, true pressure)")
    print("per step: settling s / overshoot % / SSE %; pulsation and sensor noise x1.5 at every corner\n")
    print("| corner | 2->4 bar | 4->3 bar | 3->5 bar | 5->2 bar | dose % | meets targets |")
    print("|---|---|---|---|---|---|---|")
    reports, misses = {}, 0
    for name, sets in corners(rig_a):
        step = run_rigd(a.rigd, a.config, STEP, None, a.set + sets)
        field = run_rigd(a.rigd, a.config, FIELD, None, a.set + sets)
        reports[name] = {"step": step, "field-pass": field, "sets": sets}
        steps = step["control"]["steps"]
        dose = field["control"]["dose_error_pct"]
        ok = abs(dose) <= TARGETS["dose_pct"]
        cells = []
        for s in steps[1:]:  # step 0 is the start at 2 bar
            cells.append(f"{fmt(s['settling_s'], '.3f')} / {s['overshoot_pct']:.1f} / "
                         f"{s['steady_state_error_pct']:.2f}")
        for s in steps:
            ok &= (s["settling_s"] is not None and s["settling_s"] <= TARGETS["settling_s"]
                   and s["overshoot_pct"] <= TARGETS["overshoot_pct"]
                   and s["steady_state_error_pct"] <= TARGETS["sse_pct"])
        if sets:
            misses += not ok
        print(f"| {name} | " + " | ".join(cells) + f" | {dose:+.2f} | {'yes' if ok else 'no'} |")
    print(f"\n{misses} of 8 corners miss a target (settling <= 1.5 s, overshoot <= 10 %, SSE <= 1 %, "
          f"dose within +/-2 %).")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(reports, f, indent=2)


if __name__ == "__main__":
    main()
