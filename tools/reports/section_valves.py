#!/usr/bin/python3
"""Rig A section valves as they are: the robustness table for section valves (docs/section-valves.md).

Runs spray-rigd in simulated time with config/rig-a.toml, nothing told about the section valves
(section_compensation.section_switch_s = -1: the daemon learns them), on the sections scenarios at
2.0 and 2.8 m/s. One row per simulated valve: mean time T (closing; opening 50 % slower), each
section and direction drawn within +/-30 % of it, 50 ms dead time; and a drift row (0.5-s valves
growing to 2x over the run). Each row runs on the nominal rig and on every robustness corner of
robustness.py (delays +/-25 %, dead zone +/-15 %, K_m +/-15 %, noise x1.5): the table shows the
worst over them.

Per row and speed: supervisor faults raised from the first section switch on (any over_pressure,
a latched shutdown; those of the start-up from a closed boom in their own column), the worst peak while
learning, and "after learning" (benchmarks.md: changes whose every section and direction switched
twice before): worst peak with the rigs.md instant-valve floor of those changes beside it, and
the slowest recovery with the floor the learnt range leaves beside it (recovery_floor) and, for
the rows up to 0.2 s, the strict floor of the slowest corner's own changes on its own return valve
(strict_recovery_floor: no plan that keeps the learnt range's safe end under the ceiling recovers
sooner). For those rows at 2.8 m/s also the same runs with the daemon told the simulated valves
exactly (told_exactly()), and their strict floor with nothing uncertain: the learnt recovery less
the told one is the cost of the learnt range's width. Targets: no fault from the first switch; after learning peak <= 1.3 x floor
(T <= 0.1 s), <= 10 % (T >= 0.5 s), recovery <= 0.5 s. Then, for the nominal rig, the learnt
time of each section and direction against the simulated one, and the maintenance warnings.

  /usr/bin/python3 tools/reports/section_valves.py [--rigd BUILD/daemon/spray-rigd] [--json out.json]
                                                   [--nominal-only] [--floor-only] [--set KEY=VALUE ...]
"""
import argparse
import csv
import json
import math
import os
import tempfile
import tomllib

from spray_reports import ROOT, add_rigd_argument, check_rigd, fmt, run_rigd
from robustness import corners
from sections import CONFIG, SCENARIOS, Hydraulics, other_faults

TIMES = [0.0, 0.1, 0.2, 0.5, 0.7, 1.0]
SPREAD_PCT, OPEN_FACTOR, DEAD_S = 30, 1.5, 0.05
DRIFT = (0.5, 2.0)
STEP_LIKE_S = 0.2  # rows whose changes the return valve cannot follow: the valve-travel floor applies  # mean time, factor reached at the end of the run
NOTHING_TOLD = ["section_compensation.section_switch_s=-1"]
# daemon/include/spray/daemon/fault_ids.hpp: the telemetry's fault bits
FAULT_BITS = {2: "over_pressure", 3: "over_pressure_hard", 8: "section_mismatch"}


def valve_sets(mean_s, drift=None, duration_s=32.0):
    sets = [f"sim.section_valves.mean_s={mean_s}", f"sim.section_valves.spread_pct={SPREAD_PCT}",
            f"sim.section_valves.open_factor={OPEN_FACTOR}", f"sim.section_valves.dead_time_s={DEAD_S}"]
    if drift:
        sets += [f"sim.section_valves.drift_factor={drift}", f"sim.section_valves.drift_over_s={duration_s}"]
    return sets


def dead_window(v):
    """The dead-time window a plan takes for one valve, and the onsets it was learnt from."""
    if "dead_lo_s" not in v:
        return "-"
    est = f"{v['dead_s']:.3f} +/- {v['dead_unc_s']:.3f}, " if v.get("dead_unc_s", 0.0) > 0.0 else ""
    return f"{est}{v['dead_lo_s']:.3f}-{v['dead_hi_s']:.3f} ({v['dead_onsets']})"


def learnt_changes(changes):
    """Indices of the changes whose every changed section and direction had two switches before."""
    seen, out = {}, []
    for i, c in enumerate(changes):
        moved = [(b, bool((c["to_mask"] >> b) & 1)) for b in range(64)
                 if ((c["from_mask"] ^ c["to_mask"]) >> b) & 1]
        if moved and all(seen.get(k, 0) >= 2 for k in moved):
            out.append(i)
        for k in moved:
            seen[k] = seen.get(k, 0) + 1
    return out


def fault_onsets(csv_path, t_first):
    """Faults raised (a bit's rising edge in the telemetry) from the first section change on, and
    before it (the start-up from a closed boom, no section switched yet)."""
    after, before, prev = {}, {}, 0
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            bits = int(row["faults"])
            for b, name in FAULT_BITS.items():
                if bits >> b & 1 and not prev >> b & 1:
                    d = after if float(row["t_s"]) >= t_first else before
                    d[name] = d.get(name, 0) + 1
            prev = bits
    return after, before


def run(rigd, scen, sets):
    """One run: its report and the faults from the first switch on / before it."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "t.csv")
        r = run_rigd(rigd, CONFIG, scen, None, sets, csv_path=path)
        t_first = min((c["t_s"] for c in r["control"]["sections"]), default=0.0)
        r["faults_from_first_switch"], r["faults_before_first_switch"] = fault_onsets(path, t_first)
    return r


def figures(report, hyd, p_set):
    ch = report["control"]["sections"]
    faults = report["faults_from_first_switch"]
    learnt = learnt_changes(ch)
    floor = max((hyd.floor_pct(p_set, hyd.nozzles(ch[i]["from_mask"]), hyd.nozzles(ch[i]["to_mask"]))
                 for i in learnt), default=float("nan"))
    rec = [ch[i]["recovery_s"] for i in learnt]
    return {"faults": faults, "startup": report["faults_before_first_switch"],
            "all_faults": other_faults(report),
            "over_pressure": any(k.startswith("over_pressure") for k in faults),
            "latched": bool(faults.get("over_pressure_hard") or faults.get("section_mismatch")),
            "peak_all": max(c["peak_deviation_pct"] for c in ch),
            "peak_learnt": max((ch[i]["peak_deviation_pct"] for i in learnt), default=float("nan")),
            "floor_learnt": floor,
            "recovery_learnt": None if any(r is None for r in rec) else max(rec, default=0.0),
            "learnt_changes": len(learnt)}


def recovery_floor(cfg, hyd, p_set, mean_s, changes):
    """The least recovery the learnt range allows, on the simulator's balance. Once learnt, a
    valve's range is at least +/- (half a feedback frame + max(margin_pct x T, margin_ms)); the plan
    runs closing valves at the fast end of it and opening ones at the slow end, and takes the dead
    time (not told: the end switches cannot see it) at 0 when closing and at dead_max_s when
    opening, with the return valve holding p_set for the planned nozzles (ideal following). The
    real ramp (T; opening 1.5 T; after 50 ms dead time) leaves the pressure off by the nozzles
    between the two ramps: where that exceeds 5 %, recovery cannot come before the later of the
    two ends (delay + that end after the request)."""
    sv, sc = cfg["section_valves"], cfg["sim"]["rig_a"]
    worst_s, worst_dev = 0.0, 0.0
    for a, b in changes:
        nf, nt = hyd.nozzles(a), hyd.nozzles(b)
        opening = nt > nf
        T = DEAD_S + mean_s * (OPEN_FACTOR if opening else 1.0)
        u = 0.5e-3 * sv["feedback_period_ms"] + max(0.01 * sv["margin_pct"] * T, 1e-3 * sv["margin_ms"])
        T_plan = T + u if opening else max(T - u, 1e-3)
        d_plan = min(sv["dead_max_s"], T_plan) if opening else 0.0

        def ramp(t, d, total):
            return min(1.0, max(0.0, (t - d) / max(total - d, 1e-3)))
        dev = 0.0
        for k in range(1, 400):
            t = k * 1.5 * max(T, T_plan) / 400
            n_plan = nf + (nt - nf) * ramp(t, d_plan, T_plan)
            n_real = nf + (nt - nf) * ramp(t, DEAD_S, T)
            lo, hi = hyd.x_min, hyd.x_max
            for _ in range(60):  # the return-valve angle that holds p_set for the planned nozzles
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if hyd.pressure(mid, n_plan) < p_set else (lo, mid)
            dev = max(dev, abs(hyd.pressure(0.5 * (lo + hi), n_real) / p_set - 1.0))
        delay = sc["delay_up_s"] if opening else sc["delay_down_s"]
        worst_dev = max(worst_dev, dev)
        if dev > 0.05:
            worst_s = max(worst_s, delay + max(T, T_plan))
    return worst_s, 100.0 * worst_dev


def corner_valve(rig_a, csets):
    """The return valve of a robustness corner (its --set list): delay down/up, c0, K_m."""
    v = {k: rig_a[k] for k in ("delay_down_s", "delay_up_s", "c0_v", "k_m_deg_per_vs")}
    for s in csets:
        k, _, val = s.partition("=")
        if k.startswith("sim.rig_a.") and k[len("sim.rig_a."):] in v:
            v[k[len("sim.rig_a."):]] = float(val)
    return v


def ramps(report, a, b, hyd, told=False):
    """Per changed section of a change (a -> b masks): its nozzles, the sign of its move, the real
    ramp (start, end after the section command: the simulated dead time and switching time) and
    the safe end of the daemon's learnt range at the run's end (closing: the fast end, from the
    dead time's lower bound to the range's lower end lo_s; opening: the slow end, from its upper
    bound to hi_s): the ramp that would leave the fewest nozzles open. told: the safe ramp is
    the real one (nothing uncertain)."""
    sv = report.get("section_valves") or {}
    sim, secs = sv.get("simulated"), {s["section"] - 1: s for s in sv.get("sections", [])}
    if not sim:
        return None
    dead, out = sim.get("dead_time_s", 0.0), []
    for i in range(len(hyd.per_section)):
        if not (((a ^ b) >> i) & 1):
            continue
        opening = bool((b >> i) & 1)
        real = (dead, dead + sim["open_s" if opening else "close_s"][i])
        safe = real
        if not told and i in secs:
            e = secs[i]["open" if opening else "close"]
            end = e.get("hi_s", e["total_s"] + e["uncertainty_s"]) if opening else \
                e.get("lo_s", max(e["total_s"] - e["uncertainty_s"], 0.0))
            start = e.get("dead_hi_s" if opening else "dead_lo_s", 0.0)
            safe = (min(start, end), end)
        out.append((hyd.per_section[i], 1.0 if opening else -1.0, real, safe))
    return out


def strict_recovery_floor(cfg, hyd, p_set, changes, valve, dt=1e-3):
    """A lower bound on the recovery of a change on the simulator's model (static balance: the
    pressure follows the return valve and the open nozzles at once). Assumes: the return valve is
    the corner's own, still until its delay after the request (delay_down_s for a lowering move,
    delay_up_s for a raising one) and no faster than full voltage, K_m (u_max - c0); every changed
    section is commanded at one time t_c >= the request and ramps linearly in open nozzles as the
    simulated valve does; the pressure never exceeds ceiling_bar with the real nozzles nor with the
    safe end of the learnt range (ramps()): the plan cannot know the valve is later. Over every
    t_c (10-ms grid, refined to 1 ms around the best) and every return-valve path within those
    bounds, the least time after which the pressure can stay within +/-5 % of p_set. changes: list
    of (nozzles from, ramps()). The worst over them."""
    r = hyd
    k, ceiling = r.k_n, cfg["section_compensation"]["ceiling_bar"]
    u_max = cfg["actuator"]["u_max_v"]
    v = valve["k_m_deg_per_vs"] * (u_max - valve["c0_v"]) * dt
    d_lo, d_hi = valve["delay_down_s"], valve["delay_up_s"]

    def x_at(p, n):  # the static balance inverted: the angle where n nozzles hold p
        c = r.q_p / math.sqrt(p * 1e5)
        s0 = r.q_p / (c + r.n0 * k - n * k)
        return (r.beta - s0 * r.gamma) / (s0 - r.alpha)

    def ramp(t, s, e):
        return 1.0 if t >= e else 0.0 if t <= s else (t - s) / (e - s)

    def feasible(nf, rs, t_c, t_r):
        x0 = x_at(p_set, nf)
        a = b = x0
        t_end = t_c + max(max(q[2][1], q[3][1]) for q in rs)
        steps = int(max(t_r, t_end) / dt) + 2
        for j in range(steps):
            t = j * dt
            if t >= d_lo:
                a -= v
            if t >= d_hi:
                b += v
            n_real = nf + sum(kn * sg * ramp(t - t_c, *re) for kn, sg, re, _ in rs)
            n_safe = nf + sum(kn * sg * ramp(t - t_c, *sa) for kn, sg, _, sa in rs)
            b = min(b, x_at(ceiling, n_real), x_at(ceiling, n_safe))
            if t >= t_r:
                a = max(a, x_at(0.95 * p_set, n_real))
                b = min(b, x_at(1.05 * p_set, n_real))
            if a > b:
                return False
        return True

    def least_t_r(nf, rs, t_c, hi=2.0):
        if not feasible(nf, rs, t_c, hi):
            return float("inf")
        lo = 0.0
        if feasible(nf, rs, t_c, lo):
            return 0.0
        while hi - lo > 1e-3:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if feasible(nf, rs, t_c, mid) else (mid, hi)
        return hi

    out = 0.0
    for nf, rs in changes:
        coarse = sorted((least_t_r(nf, rs, 0.01 * i), 0.01 * i) for i in range(61))
        best = coarse[0][0]
        for _, tc in coarse[:3]:
            for j in range(-9, 10):
                if tc + 1e-3 * j >= 0.0:
                    best = min(best, least_t_r(nf, rs, tc + 1e-3 * j))
        out = max(out, best)
    return out


def told_exactly(report):
    """--set that tell the daemon the simulated valves exactly: each section's command -> end
    position time both ways and the dead time (learning stays on, the told times are planned as
    told while the measurements agree with them)."""
    sim = report["section_valves"]["simulated"]
    d = sim.get("dead_time_s", 0.0)
    return [f"section_valves.close_s=[{', '.join(f'{d + t:.6f}' for t in sim['close_s'])}]",
            f"section_valves.open_s=[{', '.join(f'{d + t:.6f}' for t in sim['open_s'])}]",
            f"section_valves.dead_time_s={d}"]


def slower(slowest, r, f, cfg, hyd, p_set, valve, told=False):
    """(recovery, floor) of the slower of two runs: the floor is strict_recovery_floor() of the
    run's slowest learnt changes."""
    rec = f["recovery_learnt"]
    rec = float("inf") if rec is None else rec
    if rec <= slowest[0]:
        return slowest
    ch = r["control"]["sections"]
    own = [(hyd.nozzles(ch[i]["from_mask"]), ramps(r, ch[i]["from_mask"], ch[i]["to_mask"], hyd, told))
           for i in learnt_changes(ch) if ch[i]["recovery_s"] is None or ch[i]["recovery_s"] >= rec]
    return rec, strict_recovery_floor(cfg, hyd, p_set, own, valve)


def worst(a, b):
    if a is None:
        return b
    r = dict(a)
    for key in ("faults", "startup", "all_faults"):
        r[key] = {k: max(a[key].get(k, 0), b[key].get(k, 0)) for k in {**a[key], **b[key]}}
    for k in ("over_pressure", "latched"):
        r[k] = a[k] or b[k]
    for k in ("peak_all", "peak_learnt"):
        r[k] = max(a[k], b[k])
    r["recovery_learnt"] = (None if a["recovery_learnt"] is None or b["recovery_learnt"] is None
                            else max(a["recovery_learnt"], b["recovery_learnt"]))
    return r


def target(mean_s, f):
    if mean_s <= 0.1:
        return f"<= {1.3 * f['floor_learnt']:.1f} (1.3 x floor)"
    return "<= 10" if mean_s >= 0.5 else "-"


def met(mean_s, f):
    ok = not f["over_pressure"] and not f["latched"]
    if mean_s <= 0.1:
        ok &= f["peak_learnt"] <= 1.3 * f["floor_learnt"]
    elif mean_s >= 0.5:
        ok &= f["peak_learnt"] <= 10.0
    return ok and f["recovery_learnt"] is not None and f["recovery_learnt"] <= 0.5


def scenario_changes(path):
    """(from mask, to mask) of each section change of a scenario file."""
    with open(os.path.join(ROOT, path), "rb") as f:
        rows = tomllib.load(f)["events"]["sections"]
    masks = [sum(1 << i for i, o in enumerate(r["open"]) if o) for r in rows]
    return [(a, b) for a, b in zip(masks, masks[1:]) if a != b]


def return_valve_floor(cfg, hyd, mps, scen):
    """Can any return-valve plan keep p under the ceiling at the worst robustness corners? On the
    simulator's balance (Hydraulics) with instant section valves, the worst case. Closing sections:
    the valve must have opened to where the new nozzles hold ceiling_bar before they close; at full
    voltage that takes the corner's delay plus the travel at its speed, K_m (u_max - c0). The plan
    uses the identified delay and speed; the needed lead is set beside it and beside max_lead_s.
    Opening sections need no pre-move at all (the pressure then dips): the plan's pre-move up to
    the ceiling with the old nozzles overshoots on a faster valve (K_m +15 %, dead zone -15 %)."""
    r, sc = cfg["sim"]["rig_a"], cfg["section_compensation"]
    ceiling, lead_max = sc["ceiling_bar"], sc["max_lead_s"]
    u_max = cfg["actuator"]["u_max_v"]
    p_set = hyd.set_point(mps)
    P = hyd.pressure

    def x_at(p, n):  # the pressure grows with the angle: the position that holds p with n nozzles
        lo, hi = hyd.x_min, hyd.x_max
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if P(mid, n) < p else (lo, mid)
        return 0.5 * (lo + hi)

    def speed(z, k):
        return k * r["k_m_deg_per_vs"] * (u_max - z * r["c0_v"])

    print(f"\nReturn-valve floor at {mps} m/s ({scen}, p_set {p_set:.2f} bar, instant section valves):")
    print("| change | nozzles | travel to hold <= ceiling deg | lead planned s | lead needed, "
          "h +25 % dz +15 % K_m -15 % s | max_lead_s | a plan exists |")
    print("|---|---|---|---|---|---|---|")
    for a, b in scenario_changes(scen):
        nf, nt = hyd.nozzles(a), hyd.nozzles(b)
        if nt >= nf:
            continue
        x0 = x_at(p_set, nf)
        dx = x0 - x_at(ceiling, nt)
        planned = r["delay_down_s"] + dx / speed(1.0, 1.0)
        needed = 1.25 * r["delay_down_s"] + dx / speed(1.15, 0.85)
        print(f"| {a:04b} -> {b:04b} | {nf} -> {nt} | {dx:.2f} | {planned:.3f} | {needed:.3f} | {lead_max:.2f} "
              f"| {'yes' if needed <= lead_max else 'no'} |")
    print("| change | nozzles | pre-move planned deg | p before the switch planned bar | same plan, "
          "K_m +15 % dz -15 %: bar | floor (no pre-move) bar |")
    print("|---|---|---|---|---|---|")
    for a, b in scenario_changes(scen):
        nf, nt = hyd.nozzles(a), hyd.nozzles(b)
        if nt <= nf:
            continue
        x0 = x_at(p_set, nf)
        # rigs.md split: equal deviations either side of the switch, the old nozzles' side kept
        # under the ceiling
        lo, hi = x0, x_at(p_set, nt)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if P(mid, nf) - p_set < p_set - P(mid, nt) else (lo, mid)
        x_mid = min(0.5 * (lo + hi), x_at(ceiling, nf))
        dx = x_mid - x0
        fast = dx * speed(0.85, 1.15) / speed(1.0, 1.0)
        print(f"| {a:04b} -> {b:04b} | {nf} -> {nt} | {dx:+.2f} | {P(x_mid, nf):.2f} | {P(x0 + fast, nf):.2f} "
              f"| {p_set:.2f} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--json", help="also write all reports here")
    ap.add_argument("--nominal-only", action="store_true", help="skip the robustness corners")
    ap.add_argument("--set", action="append", default=[], help="extra spray-rigd --set for every run")
    ap.add_argument("--floor-only", action="store_true", help="only the return-valve floor at 2.8 m/s (no runs)")
    a = ap.parse_args()
    with open(os.path.join(ROOT, CONFIG), "rb") as f:
        cfg = tomllib.load(f)
    hyd = Hydraulics(cfg)
    if a.floor_only:
        return_valve_floor(cfg, hyd, *SCENARIOS[-1])
        return
    check_rigd(a.rigd)
    rig_corners = [("nominal", [])] + ([] if a.nominal_only else
                                       [(n, s) for n, s in corners(cfg["sim"]["rig_a"]) if s])
    rows = [(f"T {t:.1f} s", t, valve_sets(t)) for t in TIMES]
    rows.append((f"T {DRIFT[0]:.1f} s, drift to {DRIFT[1]:.0f}x", DRIFT[0], valve_sets(DRIFT[0], DRIFT[1])))

    print(f"Section valves as they are, {CONFIG}, nothing told (learnt online), sections scenarios;")
    print(f"each section and direction within +/-{SPREAD_PCT} % of T, opening {OPEN_FACTOR}x slower, "
          f"{1e3 * DEAD_S:.0f} ms dead time; worst over {len(rig_corners)} rig corner(s)\n")
    print("| plant valves | m/s | faults | latched | peak while learning % | learnt: peak % "
          "| floor % | target % | recovery s | recovery floor s (range's deviation %) "
          "| recovery floor s, worst corner (learnt range) | told exactly: recovery s | its floor s "
          "| meets | before the first switch |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    reports, nominal = {}, {}
    for name, mean_s, vsets in rows:
        for mps, scen in SCENARIOS:
            p_set = hyd.set_point(mps)
            w = None
            ch_learnt = None
            slowest = slowest_told = (-1.0, 0.0)  # the worst corner's recovery and its floor
            wt = None  # told exactly
            for cname, csets in rig_corners:
                r = run(a.rigd, scen, a.set + NOTHING_TOLD + vsets + csets)
                reports[f"{name}, {mps} m/s, {cname}"] = r
                if cname == "nominal":
                    nominal[(name, mps)] = r
                f = figures(r, hyd, p_set)
                w = worst(w, f)
                ch = r["control"]["sections"]
                if ch_learnt is None:
                    ch_learnt = [(ch[i]["from_mask"], ch[i]["to_mask"]) for i in learnt_changes(ch)]
                if mean_s > STEP_LIKE_S:
                    continue
                valve = corner_valve(cfg["sim"]["rig_a"], csets)
                slowest = slower(slowest, r, f, cfg, hyd, p_set, valve)
                if mps == SCENARIOS[-1][0]:  # the same run, told the simulated valves exactly
                    rt = run(a.rigd, scen, a.set + NOTHING_TOLD + vsets + csets + told_exactly(r))
                    reports[f"{name}, {mps} m/s, {cname}, told exactly"] = rt
                    ft = figures(rt, hyd, p_set)
                    wt = worst(wt, ft)
                    slowest_told = slower(slowest_told, rt, ft, cfg, hyd, p_set, valve, told=True)
            rec_floor, rec_dev = recovery_floor(cfg, hyd, p_set, mean_s, ch_learnt) if mean_s > 0 else (0.0, 0.0)
            faults = ", ".join(f"{k} x{v}" for k, v in sorted(w["faults"].items()) if v) or "none"
            startup = ", ".join(f"{k} x{v}" for k, v in sorted(w["startup"].items()) if v) or "none"
            print(f"| {name} | {mps} | {faults} | {'yes' if w['latched'] else 'no'} | {w['peak_all']:.1f} "
                  f"| {w['peak_learnt']:.1f} | {w['floor_learnt']:.1f} | {target(mean_s, w)} "
                  f"| {fmt(w['recovery_learnt'], '.3f')} | {rec_floor:.2f} ({rec_dev:.1f}) "
                  f"| {f'{slowest[1]:.3f}' if mean_s <= STEP_LIKE_S else '-'} "
                  f"| {fmt(wt['recovery_learnt'], '.3f') if wt else '-'}"
                  f"{' (over_pressure)' if wt and (wt['over_pressure'] or wt['latched']) else ''} "
                  f"| {f'{slowest_told[1]:.3f}' if wt else '-'} "
                  f"| {'yes' if met(mean_s, w) else 'no'} | {startup} |")

    print("\nLearnt (command -> end position, +/- uncertainty) against simulated, nominal rig at 2.0 m/s:")
    print("| plant valves | section | close: simulated s | learnt s | open: simulated s | learnt s "
          "| switches c/o | warnings | dead: simulated s | learnt close / open: estimate, window planned s (onsets) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, mean_s, _ in rows:
        r = nominal[(name, 2.0)]
        sv = r.get("section_valves")
        if not sv:
            continue
        sim = sv.get("simulated", {})
        dead, drift = sim.get("dead_time_s", 0.0), sim.get("drift_factor", 1.0)
        for s in sv["sections"]:
            i = s["section"] - 1
            c, o = s["close"], s["open"]
            if c["switches"] == 0 and o["switches"] == 0:
                continue
            sim_c = dead + sim["close_s"][i] if sim else float("nan")
            sim_o = dead + sim["open_s"][i] if sim else float("nan")
            d = "" if drift == 1.0 else f" (-> {dead + drift * sim['close_s'][i]:.3f})"
            do = "" if drift == 1.0 else f" (-> {dead + drift * sim['open_s'][i]:.3f})"
            warn = ", ".join(w for w, on in (("slowed", s["slowed"]), ("slower than section_mismatch_ms",
                                                                      s["deadline_short"])) if on) or "-"
            print(f"| {name} | {s['section']} | {sim_c:.3f}{d} | {c['total_s']:.3f} +/- {c['uncertainty_s']:.3f} "
                  f"| {sim_o:.3f}{do} | {o['total_s']:.3f} +/- {o['uncertainty_s']:.3f} "
                  f"| {c['switches']}/{o['switches']} | {warn} | {dead:.3f} | {dead_window(c)} / {dead_window(o)} |")
    print("\nTargets (issue): no over_pressure fault and no latched shutdown in any row from the first switch;"
          "\nafter learning peak <= 1.3 x floor for T <= 0.1 s, <= 10 % for T >= 0.5 s, recovery <= 0.5 s."
          "\nThe floor is the rigs.md instant-valve floor of the learnt changes (ideal pre-positioning).")
    return_valve_floor(cfg, hyd, *SCENARIOS[-1])
    if a.json:
        with open(a.json, "w") as f:
            json.dump(reports, f, indent=2)


if __name__ == "__main__":
    main()
