#!/usr/bin/env python3
"""Rig A: fuzzy gain-scheduled PID against PID, the way paper 001 Table 3 compares them.

1. The closed-loop Ziegler–Nichols experiment (001 §3.2): the PID runs P-only on
   tests/closed_loop_fuzzy/zn-p-only.toml (2 -> 3 bar, held) and the gain is raised until the
   true pressure oscillates with a sustained amplitude: Kcr, and the period Tcr. Prints the sweep
   and the Z–N PID (0.6 Kcr, Tcr/2, Tcr/8).
2. The rate-change scenario (benchmarks.md scenario 3, shaped like 001 Fig. 7) with the Z–N PID,
   the shipped PID ([controller.pid]: Z–N + manual adjustment), the shipped fuzzy PID
   ([controller.fuzzy_pid]) and the fuzzy PID with its stage gains at 0 (its PID core alone):
   IAE and L2 side by side with the improvement %, next to the paper's own numbers.
   Figures are means over --seeds (sensor noise seeds), true pressure, benchmarks.md definitions.

  tools/reports/fuzzy_vs_pid.py [--rigd BUILD/daemon/spray-rigd] [--seeds 1,2,3,4,5]
                                [--skip-kcr] [--json out.json]
"""
import argparse
import csv
import json
import os
import statistics
import sys
import tempfile

from spray_reports import ROOT, add_rigd_argument, check_rigd, run_rigd
CONFIG = "config/rig-a.toml"
RATE_CHANGE = "config/scenarios/rate-change.toml"
STEP = "config/scenarios/step-rig-a.toml"
ZN_SCENARIO = "tests/closed_loop_fuzzy/zn-p-only.toml"
ZN_WINDOW = (20.0, 30.0)     # judged window: 18 s after the step
ZN_SUSTAINED_BAR = 0.05      # half peak-to-peak of the error that counts as oscillating
# 001 Table 3 (flow loop: IAE in L, L2 in L/min) and its printed "Melhora (%)".
PAPER = {"pid": (9.060, 2.990), "fuzzy": (7.280, 2.880), "improvement": (25.00, 4.00)}


def run(rigd, scenario, controller, sets=(), seed=None, csv_path=None):
    return run_rigd(rigd, CONFIG, scenario, controller, sets, seed, csv_path)


def oscillation(csv_path, t0, t1):
    """Half peak-to-peak of p_true - p_set over [t0, t1), and the period from mean crossings."""
    t, e = [], []
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            ts = float(row["t_s"])
            if t0 <= ts < t1:
                t.append(ts)
                e.append(float(row["p_true_bar"]) - float(row["p_set_bar"]))
    amp = (max(e) - min(e)) / 2.0
    mean = statistics.fmean(e)
    cross = [t[i] for i in range(1, len(e)) if (e[i] - mean) * (e[i - 1] - mean) < 0]
    period = 2.0 * (cross[-1] - cross[0]) / (len(cross) - 1) if len(cross) >= 3 else None
    return amp, period, mean


def p_only(rigd, kp):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "t.csv")
        run(rigd, ZN_SCENARIO, "pid",
            [f"controller.pid.kp={kp}", "controller.pid.ti_s=0", "controller.pid.td_s=0"],
            csv_path=path)
        return oscillation(path, *ZN_WINDOW)


def find_kcr(rigd):
    print(f"Closed-loop Ziegler–Nichols on the simulated Rig A ({ZN_SCENARIO}), P-only:")
    print(f"  {'Kp [V/bar]':>10}  {'half p-p [bar]':>14}  {'period [s]':>10}  {'mean error [bar]':>16}")
    results = {}

    def probe(kp):
        amp, period, mean = p_only(rigd, kp)
        results[kp] = (amp, period)
        print(f"  {kp:10.3f}  {amp:14.3f}  {period if period else float('nan'):10.3f}  {mean:16.3f}")
        return amp >= ZN_SUSTAINED_BAR and period is not None

    lo, hi = None, None
    for kp in (2, 4, 6, 8, 10, 12, 14, 16, 20):
        if probe(kp):
            hi = kp
            break
        lo = kp
    if hi is None:
        sys.exit("no sustained oscillation up to Kp = 20 V/bar")
    while hi - lo > 0.05:  # the onset is abrupt (dead zone): bisect it
        mid = round((lo + hi) / 2, 3)
        if probe(mid):
            hi = mid
        else:
            lo = mid
    kcr, tcr = hi, results[hi][1]
    print(f"  => Kcr = {kcr:.2f} V/bar (sustained oscillation, half p-p {results[hi][0]:.2f} bar), "
          f"Tcr = {tcr:.3f} s; highest gain that settles: {lo:.2f} V/bar")
    return kcr, tcr


def rate_change(rigd, controller, sets, seeds):
    reps = [run(rigd, RATE_CHANGE, controller, sets, seed) for seed in seeds]
    iae = [r["control"]["iae_bar_s"] for r in reps]
    l2 = [r["control"]["l2_bar"] for r in reps]
    return {"iae": statistics.fmean(iae), "l2": statistics.fmean(l2), "iae_seeds": iae,
            "gains": reps[0].get("controller_gains")}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--seeds", default="1,2,3,4,5", help="sim.seed values to average over")
    ap.add_argument("--skip-kcr", action="store_true", help="skip the Kcr/Tcr experiment")
    ap.add_argument("--json", help="also write the figures here")
    a = ap.parse_args()
    check_rigd(a.rigd)
    try:
        seeds = [int(s) for s in a.seeds.split(",") if s.strip()]
    except ValueError:
        sys.exit(f"--seeds: expected comma-separated integers, got {a.seeds!r}")
    if not seeds:
        sys.exit("--seeds: at least one seed")

    rows = []  # (label, figures)
    out = {"seeds": seeds}
    if not a.skip_kcr:
        kcr, tcr = find_kcr(a.rigd)
        kp, ti, td = 0.6 * kcr, tcr / 2.0, tcr / 8.0  # 001 §3.2 / Ogata: PID row
        print(f"  Z–N PID: Kc = 0.6 Kcr = {kp:.2f} V/bar, Ti = Tcr/2 = {ti:.3f} s, "
              f"Td = Tcr/8 = {td:.4f} s\n")
        out["kcr"] = {"kcr_v_per_bar": kcr, "tcr_s": tcr, "kp": kp, "ti_s": ti, "td_s": td}
        rows.append(("PID, Z–N only", rate_change(
            a.rigd, "pid", [f"controller.pid.kp={kp}", f"controller.pid.ti_s={ti}",
                            f"controller.pid.td_s={td}"], seeds)))
    pid = rate_change(a.rigd, "pid", [], seeds)
    fuzzy = rate_change(a.rigd, "fuzzy-pid", [], seeds)
    core = rate_change(a.rigd, "fuzzy-pid", ["controller.fuzzy_pid.g_kc=0",
                                             "controller.fuzzy_pid.g_ti_s=0",
                                             "controller.fuzzy_pid.g_td_s=0"], seeds)
    rows += [("PID (shipped)", pid), ("PID-Fuzzy (shipped)", fuzzy),
             ("PID-Fuzzy, stage gains 0", core)]

    def impr(ref, x):  # 001's "Melhora": its 25 % / 4 % are (PID - fuzzy) / fuzzy
        return 100.0 * (ref - x) / x

    print(f"Rate-change scenario (Rig A, {CONFIG}), mean of seeds {seeds}; true pressure")
    print(f"  {'controller':<26} {'IAE [bar·s]':>11} {'L2 [bar]':>9} {'IAE impr.':>10} "
          f"{'L2 impr.':>9}   gains (Kc range, Stage-4 updates)")
    for label, r in rows:
        g = r["gains"]
        gains = (f"Kc {g['kp_min']:.2f}..{g['kp_max']:.2f}, Ti {g['ti_min_s']:.3f}..{g['ti_max_s']:.3f} s, "
                 f"{g['changes']} updates") if g else "-"
        print(f"  {label:<26} {r['iae']:11.3f} {r['l2']:9.4f} {impr(pid['iae'], r['iae']):+9.1f}% "
              f"{impr(pid['l2'], r['l2']):+8.1f}%   {gains}")
    print("  (improvement over the shipped PID as 001 computes it: (PID − row)/row; > 0 is better)")
    fz_i, fz_l = impr(pid["iae"], fuzzy["iae"]), impr(pid["l2"], fuzzy["l2"])
    red_i = 100.0 * (pid["iae"] - fuzzy["iae"]) / pid["iae"]
    red_l = 100.0 * (pid["l2"] - fuzzy["l2"]) / pid["l2"]
    print("\nSide by side with 001 Table 3 (paper: flow loop on a real bench, IAE in L, L2 in L/min)")
    print(f"  {'':<22} {'paper IAE':>9} {'paper L2':>9} {'ours IAE':>9} {'ours L2':>9}")
    print(f"  {'PID':<22} {PAPER['pid'][0]:9.3f} {PAPER['pid'][1]:9.3f} {pid['iae']:9.3f} {pid['l2']:9.4f}")
    print(f"  {'PID-Fuzzy':<22} {PAPER['fuzzy'][0]:9.3f} {PAPER['fuzzy'][1]:9.3f} {fuzzy['iae']:9.3f} {fuzzy['l2']:9.4f}")
    pi = impr(PAPER["pid"][0], PAPER["fuzzy"][0])
    pl = impr(PAPER["pid"][1], PAPER["fuzzy"][1])
    print(f"  {'Melhora (%) printed':<22} {PAPER['improvement'][0]:9.2f} {PAPER['improvement'][1]:9.2f}")
    print(f"  {'(PID-F)/F %':<22} {pi:9.2f} {pl:9.2f} {fz_i:9.2f} {fz_l:9.2f}")
    print(f"  {'(PID-F)/PID %':<22} {100 * (PAPER['pid'][0] - PAPER['fuzzy'][0]) / PAPER['pid'][0]:9.2f} "
          f"{100 * (PAPER['pid'][1] - PAPER['fuzzy'][1]) / PAPER['pid'][1]:9.2f} {red_i:9.2f} {red_l:9.2f}")
    verdict = ("beats" if fuzzy["iae"] < pid["iae"] and fuzzy["l2"] < pid["l2"] else
               "does not beat")
    print(f"\nThe fuzzy PID {verdict} the PID on both figures here "
          f"(IAE {fz_i:+.1f} %, L2 {fz_l:+.1f} % as 001 computes it; paper: +25 %, +4 %). "
          f"Its PID core alone (stage gains 0): IAE {core['iae']:.3f}, L2 {core['l2']:.4f}, so the "
          f"scheduling itself is worth IAE {impr(core['iae'], fuzzy['iae']):+.1f} %; the fuzzy PID "
          f"has the lower IAE in {sum(f < p for f, p in zip(fuzzy['iae_seeds'], pid['iae_seeds']))}"
          f" of {len(seeds)} seeds.")
    print("  per-seed IAE: " + "; ".join(
        f"{label}: " + ", ".join(f"{v:.2f}" for v in r["iae_seeds"]) for label, r in rows))
    out["rows"] = {label: r for label, r in rows}
    # The step scenario (benchmarks.md scenario 1, the shipped seed): the same two laws.
    print(f"\nStep scenario ({STEP}), shipped seed: IAE bar·s; overshoot % per step")
    out["step"] = {}
    for c in ("pid", "fuzzy-pid"):
        ctl = run(a.rigd, STEP, c)["control"]
        os_pct = [s["overshoot_pct"] for s in ctl["steps"]]
        out["step"][c] = {"iae": ctl["iae_bar_s"], "overshoot_pct": os_pct}
        print(f"  {c:<10} IAE {ctl['iae_bar_s']:.3f}  overshoot " + " / ".join(f"{v:.1f}" for v in os_pct))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
