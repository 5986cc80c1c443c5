#!/usr/bin/python3
"""Rig A section switching (benchmarks.md scenario 4, issue 8): the sections table and its plot.

Runs spray-rigd in simulated time with config/rig-a.toml on config/scenarios/sections.toml
(2.0 m/s, 3 bar) and sections-2.8.toml (2.8 m/s, 5.9 bar), with instant section valves and with
sim.section_switch_s = 0.5, and prints per change: the peak deviation (largest |p - p_set|/p_set
from 0.5 s before to 1.5 s after the operator's request), the recovery into +/-5 %, how late the
section valves were switched (metres at the current speed), and the floor that ideal
pre-positioning reaches with instant valves on the simulated model (rigs.md: the return-valve
angle that splits the jump equally before and after the switch, high side kept below 6.4 bar).
Also the supervisor's fault counts of every run (a routine change must raise none).

The plot (docs/sections.png) shows the true pressure of the sections scenario at both speeds
with instant valves, before and after: "before" is the default with the section-change
compensation switched off (--set section_compensation.enabled=false), "after" the
shipped default. While spray-rigd does not know that key, only the shipped default is drawn.

  /usr/bin/python3 tools/reports/sections.py [--rigd BUILD/daemon/spray-rigd] [--plot docs/sections.png]
                                             [--json out.json] [--set KEY=VALUE ...]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib

from spray_reports import ROOT, add_rigd_argument, check_rigd, fmt, run_rigd

CONFIG = "config/rig-a.toml"
SCENARIOS = [(2.0, "config/scenarios/sections.toml"), (2.8, "config/scenarios/sections-2.8.toml")]
SWITCH_TIMES = [0.0, 0.5]
RATE_LPHA = 200.0
CEILING_BAR = 6.4  # rigs.md: below the 6.5 bar soft limit
BEFORE_SETS = ["section_compensation.enabled=false"]
ISO_Q_REF = {"01": 0.4, "015": 0.6, "02": 0.8, "025": 1.0, "03": 1.2, "04": 1.6, "05": 2.0,
             "06": 2.4, "08": 3.2}  # L/min at 3 bar (ISO 10625, rigs.md)


class Hydraulics:
    """The simulator's balance (sim/src/rig_a_hydraulics.cpp), from the config's [sim.rig_a]."""

    def __init__(self, cfg):
        r = cfg["sim"]["rig_a"]
        n = cfg["nozzles"]
        self.alpha, self.beta, self.gamma = r["map_alpha"], r["map_beta"], r["map_gamma"]
        self.q_p, self.n0, self.p_max = r["pump_flow_lpm"], r["nominal_nozzles"], r["check_valve_bar"]
        self.x_min, self.x_max = r["angle_min_deg"], r["angle_max_deg"]
        self.q_ref, self.spacing = ISO_Q_REF[n["iso_size"]], n["spacing_m"]
        self.per_section = n["per_section"]
        self.k_n = self.q_ref / math.sqrt(3.0e5)

    def pressure(self, x, n):
        s0 = (self.alpha * x + self.beta) / (x + self.gamma)
        if s0 <= 0:
            return 0.0
        c = self.q_p / s0 - self.n0 * self.k_n + n * self.k_n
        if c <= 0:
            return self.p_max
        return min(self.p_max, (self.q_p / c) ** 2 / 1e5)

    def set_point(self, mps):
        q = RATE_LPHA * 60.0 * mps * self.spacing / 1e4
        return 3.0 * (q / self.q_ref) ** 2

    def nozzles(self, mask):
        return sum(k for i, k in enumerate(self.per_section) if (mask >> i) & 1)

    def _bisect(self, f):
        lo, hi = self.x_min, self.x_max
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
        return 0.5 * (lo + hi)

    def floor_pct(self, p_set, n_from, n_to):
        P = self.pressure
        x = self._bisect(lambda x: P(x, n_from) + P(x, n_to) - 2 * p_set)
        n_high = min(n_from, n_to)
        if P(x, n_high) > CEILING_BAR:
            x = self._bisect(lambda x: P(x, n_high) - CEILING_BAR)
        return 100.0 * max(abs(P(x, n_from) - p_set), abs(P(x, n_to) - p_set)) / p_set


def other_faults(report):
    return {k: v for k, v in report["supervisor"]["fault_counts"].items()
            if v and k != "speed_below_minimum"}


def rigd_knows(rigd, sets):
    cmd = [rigd, "--config", CONFIG, "--check-config"]
    for s in sets:
        cmd += ["--set", s]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True).returncode == 0


def telemetry(rigd, scenario, sets):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "t.csv")
        run_rigd(rigd, CONFIG, scenario, None, list(sets) + ["loop.telemetry_rate_hz=1000"], csv_path=path)
        cols = {}
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                for k in ("t_s", "p_set_bar", "p_true_bar", "sections_cmd"):
                    try:
                        cols.setdefault(k, []).append(float(row[k]))
                    except (TypeError, ValueError):
                        cols.setdefault(k, []).append(math.nan)
        return cols


def plot(rigd, path, extra_sets, have_before):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for ax, (mps, scen) in zip(axes, SCENARIOS):
        after = telemetry(rigd, scen, extra_sets)
        if have_before:
            before = telemetry(rigd, scen, extra_sets + BEFORE_SETS)
            ax.plot(before["t_s"], before["p_true_bar"], color="tab:red", lw=0.8,
                    label="before: compensation off")
        ax.plot(after["t_s"], after["p_true_bar"], color="tab:blue", lw=0.9,
                label="shipped default" if not have_before else "after: shipped default")
        ax.plot(after["t_s"], after["p_set_bar"], color="k", lw=0.8, ls="--", label="set point")
        ax.axhline(CEILING_BAR, color="tab:orange", lw=0.6, ls=":", label="6.4 bar ceiling")
        ax.axhline(7.0, color="tab:gray", lw=0.6, ls=":", label="7 bar check valve")
        ax2 = ax.twinx()
        ax2.step(after["t_s"], [bin(int(m)).count("1") if not math.isnan(m) else math.nan
                                for m in after["sections_cmd"]], color="tab:green", lw=0.7, where="post")
        ax2.set_ylim(0, 8)
        ax2.set_yticks([0, 1, 2, 3, 4])
        ax2.set_ylabel("sections commanded", color="tab:green")
        ax.set_ylabel("true pressure, bar")
        ax.set_title(f"sections scenario at {mps} m/s, 200 L/ha, instant section valves")
        ax.set_ylim(0, 8)
        ax.legend(loc="upper left", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t, s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"\nplot: {path}" + ("" if have_before else
                             " (shipped default only: spray-rigd has no section_compensation)"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--plot", help="write the before/after plot here (e.g. docs/sections.png)")
    ap.add_argument("--json", help="also write all reports here")
    ap.add_argument("--set", action="append", default=[], help="extra spray-rigd --set for every run")
    a = ap.parse_args()
    check_rigd(a.rigd)
    with open(os.path.join(ROOT, CONFIG), "rb") as f:
        hyd = Hydraulics(tomllib.load(f))

    reports = {}
    for mps, scen in SCENARIOS:
        p_set = hyd.set_point(mps)
        runs = {sw: run_rigd(a.rigd, CONFIG, scen, None, a.set + [f"sim.section_switch_s={sw}", f"section_compensation.section_switch_s={sw}"])
                for sw in SWITCH_TIMES}
        ctl = runs[0.0]["controller"]
        print(f"\nsections at {mps} m/s, 200 L/ha (p_set {p_set:.2f} bar), {CONFIG} ({ctl})")
        print("| t s | nozzles | floor % | instant: peak % | recovery s | offset m "
              "| 0.5-s valves: peak % | recovery s | offset m |")
        print("|---|---|---|---|---|---|---|---|---|")
        for i, c in enumerate(runs[0.0]["control"]["sections"]):
            s = runs[0.5]["control"]["sections"][i]
            n_from, n_to = hyd.nozzles(c["from_mask"]), hyd.nozzles(c["to_mask"])
            print(f"| {c['t_s']:.1f} | {n_from} -> {n_to} | {hyd.floor_pct(p_set, n_from, n_to):.1f} "
                  f"| {c['peak_deviation_pct']:.1f} | {fmt(c['recovery_s'], '.3f')} "
                  f"| {fmt(c['switch_offset_m'], '+.3f')} | {s['peak_deviation_pct']:.1f} "
                  f"| {fmt(s['recovery_s'], '.3f')} | {fmt(s['switch_offset_m'], '+.3f')} |")
        for sw in SWITCH_TIMES:
            f = other_faults(runs[sw])
            peak = max(c["peak_deviation_pct"] for c in runs[sw]["control"]["sections"])
            rec = [c["recovery_s"] for c in runs[sw]["control"]["sections"]]
            worst = "never" if any(r is None for r in rec) else f"{max(rec):.3f} s"
            print(f"  section_switch_s {sw}: worst peak {peak:.1f} %, slowest recovery {worst}, "
                  f"supervisor faults (speed_below_minimum aside): "
                  + (", ".join(f"{k} x{v}" for k, v in f.items()) or "none"))
            reports[f"{mps} m/s, section_switch_s {sw}"] = runs[sw]
    print("\nIssue 8 targets: no fault; every change back within +/-5 % in <= 0.5 s; peak <= 1.3 x floor"
          "\n(<= 35 % at 2.0 m/s, <= 57 % at 2.8 m/s) with instant valves, <= 10 % with 0.5-s valves.")
    if a.plot:
        plot(a.rigd, a.plot, a.set, rigd_knows(a.rigd, BEFORE_SETS))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(reports, f, indent=2)


if __name__ == "__main__":
    main()
