#!/usr/bin/env python3
"""Rig B: the gain-scheduled PI of paper 000 (Table 3 gains) on the step scenario, beside the paper.

Runs spray-rigd in simulated time with config/rig-b.toml on config/scenarios/step-rig-b.toml
(7 -> 12 -> 9 -> 14 -> 7 bar, 20 s each: benchmarks.md since 2026-12-16) and prints the benchmark figures per step
(benchmarks.md: true pressure, settling into +/-2 %, overshoot, steady-state error over the last
2 s) beside paper 000's "steady-state errors lower than 1 %" (Fig. 9, with the 1 % resolution).
Then, for context, the other laws that drive the time-proportioning valve, and the gain-scheduled
PI with the published tau (tau_scale = 1, see the calibration note in config/rig-b.toml).

  tools/reports/rig_b_gain_scheduled.py [--rigd BUILD/daemon/spray-rigd] [--json out.json]
"""
import argparse
import json

from spray_reports import add_rigd_argument, check_rigd, fmt, run_rigd
CONFIG = "config/rig-b.toml"
STEP = "config/scenarios/step-rig-b.toml"
PAPER_SSE_PCT = 1.0  # 000 Fig. 9 / Results: "steady-state errors lower than 1 %"
TARGET_SSE_PCT = 1.0  # this project's requirement on the 20-s steps (issue 8; issue 2 had 2 % on 10 s)
OTHERS = ["pi", "pi-split", "pid", "fuzzy-pid"]


def run(rigd, controller, sets=()):
    return run_rigd(rigd, CONFIG, STEP, controller, sets)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--json", help="also write all reports here")
    a = ap.parse_args()
    check_rigd(a.rigd)

    gs = run(a.rigd, "gain-scheduled")
    c = gs["control"]
    print("Rig B step scenario 7-12-9-14-7 bar, gain-scheduled PI with 000 Table 3's gains")
    print("(simulated time, true pressure; benchmarks.md)\n")
    print(f"{'step':<22}{'settling s':>11}{'overshoot %':>13}{'SSE %':>8}{'paper SSE %':>13}  verdict")
    for i, s in enumerate(c["steps"]):
        sse = s["steady_state_error_pct"]
        ok = s["settling_s"] is not None and sse <= TARGET_SSE_PCT
        verdict = "ok" if ok else ("settles; SSE over target" if s["settling_s"] is not None else "does not settle")
        note = " (start: a 0.04 bar step, % of it meaningless)" if i == 0 else ""
        print(f"{s['from_bar']:5.2f} -> {s['to_bar']:5.2f} t={s['t_s']:4.1f}"
              f"{fmt(s['settling_s'], '.3f'):>11}{s['overshoot_pct']:>13.1f}{sse:>8.2f}"
              f"{'< ' + format(PAPER_SSE_PCT, '.0f'):>13}  {verdict}{note}")
    print(f"IAE {c['iae_bar_s']:.2f} bar·s, L2 {c['l2_bar']:.3f} bar")
    print("\nWhy 20 s: 14 -> 7 bar is 32 -> 70 % of aperture, 7.5 s at 5 %/s. In the old 10-s step even")
    print("the valve held open from the first instant reached 7 bar only 9.41 s in (SSE >= 3.24 %);")
    print("in 20 s the valve is at rest for the whole steady window (tests/closed_loop_rig_b,")
    print("LastStepWasTravelLimitedInTenSeconds, prints both).")

    print("\nOther laws on the same valve (config/rig-b.toml), SSE % per step:")
    reports = {"gain-scheduled": gs}
    for ctl in OTHERS:
        r = run(a.rigd, ctl)
        reports[ctl] = r
        sse = " ".join(f"{s['steady_state_error_pct']:6.2f}" for s in r["control"]["steps"])
        settled = sum(s["settling_s"] is not None for s in r["control"]["steps"])
        print(f"  {ctl:<10} IAE {r['control']['iae_bar_s']:6.1f} bar·s  SSE {sse}  settled {settled}/5")

    pub = run(a.rigd, "gain-scheduled", ["sim.rig_b.tau_scale=1.0"])
    reports["gain-scheduled, tau_scale 1"] = pub
    sse = " ".join(f"{s['steady_state_error_pct']:6.2f}" for s in pub["control"]["steps"])
    settled = sum(s["settling_s"] is not None for s in pub["control"]["steps"])
    print(f"\nWith Table 2's tau used as the lag on top of the modelled travel (tau_scale = 1):")
    print(f"  gain-scheduled IAE {pub['control']['iae_bar_s']:6.1f} bar·s  SSE {sse}  settled {settled}/5")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(reports, f, indent=2)


if __name__ == "__main__":
    main()
