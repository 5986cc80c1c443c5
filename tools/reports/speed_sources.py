#!/usr/bin/python3
"""Speed sources: the field pass with wheel slip, wheel only / + radar / + GNSS, fused by spray-rigd.

The wheel reads true x (1 + slip) x calibration + soil noise: slip mean 6 %, sigma 3 % over 15 m,
12 % on a wet patch (45-60 m), a 1.5 % calibration error (config/scenarios/field-pass-slip-*.toml).
Figures come from the report, from the true ground speed (benchmarks.md "Speed figures").

Seeds: every scenario seed (soil noise, slip, radar, GNSS) is replaced by one number.
  - tuning seeds 2024 (the shipped one) and 1001-1004: [speed_fusion] jerk_psd, wheel_noise_tau_s,
    manoeuvre_*, the set-point filter on the fused speed (setpoint_*) were chosen on these, and
    the estimators are compared on these only;
    the dropout's slip predictor (relax vs hold) was chosen on these; its L and sigma come from the
    simulated slip model;
  - the knot test (knot_llr, jerk_psd between knots, manoeuvre_accel_mps2) and
    setpoint_late_noise_mps were chosen on 2024 and 1001-1024 (--knot-grid prints that grid);
  - held-out seeds 6-17 (the field-pass report's held-out soil seeds): never used to choose anything.
Printed beside the figures, on the same passes:
  - the ceiling without any speed error: the wheel and the radar both exact (no soil noise, no
    slip, no calibration error, a noise-free radar), through the same fusion and pressure loop;
  - the ideal-pressure ceiling of field_pass_limits.py (only the 1 bar floor's slow metres off).

  /usr/bin/python3 tools/reports/speed_sources.py [--rigd BUILD/daemon/spray-rigd] [--json out.json] [--tuning] [--dropout]
                                                 [--phases] [--knot-grid]
--phases: where wheel + GNSS loses its on-rate distance, by phase of the pass and per ramp (tuning
seeds, then held-out), beside the causes removed and the set point's lead on the true acceleration.
"""
import argparse
import json
import math
import os
import re
import tempfile
import tomllib

from spray_reports import ROOT, add_rigd_argument, check_rigd, run_rigd
from field_pass_limits import ceiling_pct

CONFIG = "config/rig-a.toml"
SC = "config/scenarios/"
TUNING_SEEDS = (2024, 1001, 1002, 1003, 1004)
KNOT_GRID_SEEDS = (2024,) + tuple(range(1001, 1025))  # tuning only: the knot test's settings
HELD_OUT_SEEDS = tuple(range(6, 18))
DOSE_MAX, ON_MIN, ON_MEAN_MIN = 1.0, 93.0, 94.0


def read(name):
    with open(os.path.join(ROOT, SC + name + ".toml")) as f:
        return f.read()


def exact(text):
    """The same pass with no speed error: no soil noise, slip or calibration error; exact radar."""
    t = text.replace("soil_noise_mps = 0.1", "soil_noise_mps = 0.0")
    t = re.sub(r"slip_mean = [0-9.]+", "slip_mean = 0.0", t)
    t = re.sub(r"slip_spread = [0-9.]+", "slip_spread = 0.0", t)
    t = re.sub(r"wheel_calibration = [0-9.]+", "wheel_calibration = 1.0", t)
    t = re.sub(r"wet_patch = .*\n", "", t)
    return re.sub(r"noise_frac = [0-9.]+", "noise_frac = 0.0", t)


class Runner:
    def __init__(self, rigd, d):
        self.rigd, self.d, self.n = rigd, d, 0

    def run(self, text, seed, sets=()):
        self.n += 1
        path = os.path.join(self.d, f"s{self.n}.toml")
        with open(path, "w") as f:
            f.write(text.replace("seed = 2024", f"seed = {seed}"))
        return run_rigd(self.rigd, CONFIG, path, None, sets)


def row(rep):
    c, s = rep["control"], rep["speed"]
    return {"dose_error_pct": c["dose_error_pct"], "on_rate_pct": c["on_rate_distance_pct"],
            "slip_pct": s["slip_pct"]["mean"], "slip_estimate_pct": s["slip_estimate_pct"],
            "speed_error_mean_pct": s["setpoint_speed_error_pct"]["mean"],
            "speed_error_p95_pct": s["setpoint_speed_error_pct"]["p95"],
            "speed_error_rms_pct": s["setpoint_speed_error_pct"]["rms"],
            "fused_error_rms_pct": s["fused_speed_error_pct"]["rms"],   # None: not fused (wheel only)
            "fused_error_p95_pct": s["fused_speed_error_pct"]["p95"],
            "ground_source": s["ground_source"], "windows": s.get("windows", [])}


def summary(rows):
    on = [r["on_rate_pct"] for r in rows]
    dose = [r["dose_error_pct"] for r in rows]
    return {"dose_min": min(dose), "dose_max": max(dose), "dose_worst_abs": max(abs(x) for x in dose),
            "on_min": min(on), "on_mean": sum(on) / len(on),
            "speed_error_mean": sum(r["speed_error_mean_pct"] for r in rows) / len(rows),
            "speed_error_p95_mean": sum(r["speed_error_p95_pct"] for r in rows) / len(rows),
            "speed_error_rms_mean": sum(r["speed_error_rms_pct"] for r in rows) / len(rows),
            "fused_error_rms_mean": mean_or_none([r["fused_error_rms_pct"] for r in rows]),
            "fused_error_p95_mean": mean_or_none([r["fused_error_p95_pct"] for r in rows])}


def mean_or_none(xs):
    return None if any(x is None for x in xs) else sum(xs) / len(xs)


def pair(a, b):
    return "-" if a is None or b is None else f"{a:.2f} / {b:.2f}"


def passes(rows, dose_max=DOSE_MAX, on_min=ON_MIN, on_mean=ON_MEAN_MIN):
    s = summary(rows)
    ok = s["dose_worst_abs"] <= dose_max and s["on_min"] >= on_min and s["on_mean"] >= on_mean
    return "meets" if ok else "does NOT meet"


def model_matched(text, frame_period_s=0.1):
    """[speed_fusion] settings derived from the simulator's own model of the speed sources (not
    chosen on any seed): the filter that matches the simulated wheel, slip and GNSS.
    - Soil noise: uniform draws d ~ U(-A, A) (sigma_d = A / sqrt(3)) every T, linear between two
      draws. A frame w of the way between two draws has variance sigma_d^2 ((1 - w)^2 + w^2):
      averaged over the frames' phases (100 ms frames, T = 0.2 s: at a draw and midway) that is
      3/4 sigma_d^2. Its spectrum at 0 is sigma_d^2 T (the integral of the autocovariance), which
      a Gauss-Markov process of the same variance has with tau = sigma_d^2 T / (2 sigma^2).
    - Slip: Gauss-Markov over distance, sigma_s over L metres: its variance grows by
      2 sigma_s^2 / L per metre over short distances, times calibration^2 in the wheel factor
      (the wet patch's steps and the mean reversion are not in the filter's random walk).
    - Speed profile: piecewise linear, so a jumps by da at each knot; a white jerk of the same
      mean power is sum(da^2) / duration (jumps, not Gaussian: the manoeuvre gate is not in this
      model, so it is off).
    - GNSS: its sigma and latency as simulated (already the shipped machine_selected_* keys).
    For a linear-Gaussian model of these second moments this is the least-squares causal filter."""
    import tomllib
    sc = tomllib.loads(text)
    ve, gn, ra = sc["vehicle"], sc.get("gnss", {}), sc.get("radar", {})
    a_amp, t_draw = ve["soil_noise_mps"], ve.get("soil_noise_period_s", 0.2)
    sigma_d2 = a_amp * a_amp / 3.0
    n = max(1, round(t_draw / frame_period_s))
    ws = [(k * frame_period_s / t_draw) % 1.0 for k in range(n)]
    var = sigma_d2 * sum((1 - w) ** 2 + w * w for w in ws) / len(ws)
    tau = sigma_d2 * t_draw / (2.0 * var)
    cal = ve.get("wheel_calibration", 1.0)
    q_slip = 2.0 * ve.get("slip_spread", 0.0) ** 2 / ve.get("slip_correlation_m", 1.0) * cal * cal
    pts = ve["speed"]
    slopes = [(b["mps"] - a["mps"]) / (b["t_s"] - a["t_s"]) for a, b in zip(pts, pts[1:])]
    jumps = [slopes[0]] + [b - a for a, b in zip(slopes, slopes[1:])] + [slopes[-1]]
    jerk = sum(j * j for j in jumps) / (pts[-1]["t_s"] - pts[0]["t_s"])
    # Linear-Gaussian: no knot test (its jumps are what a white jerk stands for here), and the set
    # point's filter as it was shipped with this filter.
    sets = {"wheel_sigma_mps": var ** 0.5, "wheel_noise_tau_s": tau, "slip_q_per_m": q_slip,
            "jerk_psd": jerk, "manoeuvre_nis": 0.0, "knot_llr": 0.0, "setpoint_late_noise_mps": 0.03}
    if gn:
        sets["machine_selected_sigma_mps"] = gn.get("noise_mps", 0.0)
        sets["machine_selected_latency_s"] = gn.get("latency_s", 0.0)
    if ra:
        sets["ground_sigma_pct"] = 100.0 * ra.get("noise_frac", 0.003)
    return sets


HOLD = "speed_fusion.dropout_slip_correlation_m=0"  # the old dropout: hold the last slip


def figures(rep):
    """What a scenario's figures are made of (the report also holds the config's identity)."""
    c, s = rep["control"], rep["speed"]
    return (c["dose_error_pct"], c["on_rate_distance_pct"], s.get("windows"), s.get("slip_estimate_pct"),
            s.get("wheel_calibration_learnt"), s.get("setpoint_speed_error_pct"), s.get("fused_speed_error_pct"))

def dropout_block(r, dtext, label, seeds):
    """Radar dropout 8-13 s per seed: the dose over the dropout with the shipped slip predictor
    (relax toward the learnt mean), with the old hold, the model-matched filter's; and the floors
    from the simulated slip: the exact slip at the start held, and the slip model's least-squares
    (Gauss-Markov) predictor from it; the hold's floor with the fusion's own f-hat at the start."""
    print(f"\nRadar dropout 8-13 s ({label} seeds): dose over the dropout %, relax (shipped) / hold (old) "
          "[floors: exact slip held | Gauss-Markov predictor from the exact slip] {f-hat held} "
          "<the f-hat the relax used: the true factor's mean against its mean>")
    relax = [row(r.run(dtext, s)) for s in seeds]
    hold = [row(r.run(dtext, s, [HOLD]))["windows"][0] for s in seeds]
    mm = [row(r.run(dtext, s, sets_of(model_matched(dtext))))["windows"][0] for s in seeds]
    ws = [x["windows"][0] for x in relax]
    print("  " + ", ".join(f"{s}: {w['dose_error_pct']:+.2f} / {h['dose_error_pct']:+.2f} "
                           f"[{w['slip_drift_pct']:+.2f} | {w['ou_predictor_floor_pct']:+.2f}] "
                           f"{{{h['held_estimate_error_pct']:+.2f}}} <{w['estimate_error_pct']:+.2f}>"
                           f"{'' if w['dropout_warning'] else ' (no warning)'}"
                           for s, w, h in zip(seeds, ws, hold)))

    def stats(xs):
        return (f"worst {max(abs(x) for x in xs):.2f}, {sum(abs(x) <= 2.0 for x in xs)} of {len(xs)} "
                f"within +/-2 %, RMS {(sum(x * x for x in xs) / len(xs)) ** 0.5:.2f}")
    rows = {"relax (shipped)": [w["dose_error_pct"] for w in ws],
            "hold (old)": [h["dose_error_pct"] for h in hold],
            "model-matched filter, relax": [m["dose_error_pct"] for m in mm],
            "floor: exact slip held": [w["slip_drift_pct"] for w in ws],
            "floor: Gauss-Markov predictor from the exact slip": [w["ou_predictor_floor_pct"] for w in ws],
            "floor: the fusion's f-hat held": [h["held_estimate_error_pct"] for h in hold],
            "the f-hat the relax used": [w["estimate_error_pct"] for w in ws]}
    for name, xs in rows.items():
        print(f"  {name}: {stats(xs)}")
    print(f"  dose minus the f-hat used (the pressure loop's part): relax "
          f"{min(w['dose_error_pct'] - w['estimate_error_pct'] for w in ws):+.2f} .. "
          f"{max(w['dose_error_pct'] - w['estimate_error_pct'] for w in ws):+.2f} %, hold "
          f"{min(h['dose_error_pct'] - h['estimate_error_pct'] for h in hold):+.2f} .. "
          f"{max(h['dose_error_pct'] - h['estimate_error_pct'] for h in hold):+.2f} %; "
          f"warning on {sum(w['dropout_warning'] for w in ws)} of {len(ws)}")
    return [{"seed": s, **w, "hold_dose_error_pct": h["dose_error_pct"],
             "hold_held_estimate_error_pct": h["held_estimate_error_pct"],
             "model_matched_dose_error_pct": m["dose_error_pct"]} for s, w, h, m in zip(seeds, ws, hold, mm)]


def sets_of(d):
    return [f"speed_fusion.{k}={v:.6g}" for k, v in d.items()]


def each_cause_removed(gnss_text):
    """The GNSS scenario with one cause of speed error removed at a time: the floors' rows."""
    g = gnss_text
    return {
        "GNSS without latency": (g.replace("latency_s = 0.15", "latency_s = 0.0"),
                                 ["speed_fusion.machine_selected_latency_s=0"]),
        "GNSS without noise": (g.replace("noise_mps = 0.02", "noise_mps = 0.0"), []),
        "wheel without soil noise": (g.replace("soil_noise_mps = 0.1", "soil_noise_mps = 0.0"), []),
    }


def each_summary(runner, variants, seeds):
    """(name, summary over the seeds) per variant, one at a time so that each prints as it ends."""
    for name, (text, sets) in variants.items():
        yield name, summary([row(runner.run(text, s, sets)) for s in seeds])


# Where the off-rate distance accrues: a 1 kHz trace of each pass (--telemetry-csv), the true
# speed from the scenario's profile (the simulated vehicle follows it exactly), the applied rate
# from the true pressure (sim boom: q = q_ref·√(p/p_ref), rigs.md V = q·10⁴/(60·v·s)), each metre
# put in the first phase it falls in, in the order below.
PHASES = ("ramp start (first 0.5 s)", "ramp middle", "ramp end (last 0.5 s)", "after a ramp (1 s)",
          "section change (1.5 s)", "wet-patch edge (±1 s)", "wet patch", "steady speed")
Q_REF, P_REF, SPACING = 1.2, 3.0, 0.5  # rig A: ISO 03 nozzles, 0.5 m (config/rig-a.toml [nozzles])
NOZZLES_PER_SECTION = 3  # rig A: 12 nozzles in 4 sections


def phase_of(t, s, ramps, changes, edges, patch):
    for t0, t1 in ramps:
        if t0 <= t < t1:
            return PHASES[0] if t < t0 + 0.5 else PHASES[2] if t >= t1 - 0.5 else PHASES[1]
    if any(t1 <= t < t1 + 1.0 for _, t1 in ramps):
        return PHASES[3]
    if any(tc <= t < tc + 1.5 for tc in changes):
        return PHASES[4]
    if any(abs(t - te) < 1.0 for te in edges):
        return PHASES[5]
    if any(a <= s < b for a, b in patch):
        return PHASES[6]
    return PHASES[7]


def phase_breakdown(rigd, text, path, csv_path, sets):
    """Off-rate metres and the set point's speed error (distance-weighted mean and RMS, % of the
    true speed) per phase of one pass; with the report's own on-rate to check the trace against."""
    sc = tomllib.loads(text)
    pts = sc["vehicle"]["speed"]
    ramps = [(a["t_s"], b["t_s"]) for a, b in zip(pts, pts[1:]) if a["mps"] != b["mps"]]
    changes = [e["t_s"] for e in sc["events"].get("sections", [])[1:]]
    patch = [(w["from_m"], w["to_m"]) for w in sc["vehicle"].get("wet_patch", [])]

    def v_true(t):
        for a, b in zip(pts, pts[1:]):
            if a["t_s"] <= t <= b["t_s"]:
                return a["mps"] + (b["mps"] - a["mps"]) * (t - a["t_s"]) / (b["t_s"] - a["t_s"])
        return 0.0
    rep = run_rigd(rigd, CONFIG, path, None, list(sets) + ["loop.telemetry_rate_hz=1000"], csv_path=csv_path)
    rows = []
    with open(csv_path) as f:
        head = f.readline().strip().split(",")
        it, ip, iv, ir, io = (head.index(k) for k in
                              ("t_s", "p_true_bar", "speed_filt_mps", "target_rate_lpha", "sections_fb"))
        for line in f:
            c = line.split(",")  # no section open (the first half second): not sprayed
            rows.append((float(c[it]), float(c[ip]), float(c[iv]), float(c[ir]) if int(c[io]) else 0.0,
                         NOZZLES_PER_SECTION * bin(int(c[io])).count("1")))
    s, t_prev, trace = 0.0, rows[0][0] - 0.001, []
    for t, p, vs, rate, n in rows:
        v = v_true(t)
        dt, t_prev = t - t_prev, t
        s += v * dt
        trace.append((t, s, v, dt, p, vs, rate, n))
    # the distance at which the wet patch's edges are crossed, as times
    edges = [next((t for t, x, *_ in trace if x >= m), None) for a, b in patch for m in (a, b)]
    edges = [e for e in edges if e is not None]
    out = {k: {"m": 0.0, "off_m": 0.0, "err": 0.0, "err2": 0.0, "excess_l": 0.0} for k in PHASES}
    # per ramp, with the second after it
    per_ramp = {f"{a['mps']:g} -> {b['mps']:g} m/s ({a['t_s']:g}-{b['t_s']:g} s)": [a["t_s"], b["t_s"] + 1.0, 0.0]
                for a, b in zip(pts, pts[1:]) if a["mps"] != b["mps"]}
    total = off = target_l = 0.0
    for t, x, v, dt, p, vs, rate, n in trace:
        if v <= 0.0 or not rate > 0.0:
            continue
        q = Q_REF * math.sqrt(max(p, 0.0) / P_REF)
        # the dose: volume applied against the target's over the area of the open sections
        want = rate * v * n * SPACING * dt / 1e4
        target_l += want
        bad = abs(q * 1e4 / (60.0 * v * SPACING) - rate) > 0.05 * rate
        b = out[phase_of(t, x, ramps, changes, edges, patch)]
        e = 100.0 * (vs - v) / v
        b["m"] += v * dt
        b["off_m"] += v * dt if bad else 0.0
        b["err"] += e * v * dt
        b["err2"] += e * e * v * dt
        b["excess_l"] += n * q * dt / 60.0 - want
        total += v * dt
        off += v * dt if bad else 0.0
        for w in per_ramp.values():
            if bad and w[0] <= t < w[1]:
                w[2] += v * dt
    for b in out.values():
        b["dose_pct"] = 100.0 * b["excess_l"] / target_l if target_l > 0.0 else 0.0
    return {"phases": out, "sprayed_m": total, "ramps": {k: w[2] for k, w in per_ramp.items()}, "on_rate_trace_pct": 100.0 * (1.0 - off / total),
            "on_rate_report_pct": rep["control"]["on_rate_distance_pct"]}


def phase_block(rigd, d, variants, seeds, label):
    """Per variant, the off-rate distance by phase (% of the sprayed distance, mean over the
    seeds: a column sums to 100 − the mean on-rate) and the set point's speed error by phase."""
    res = {}
    for name, (text, sets) in variants.items():
        per = []
        for sd in seeds:
            path = os.path.join(d, "phase.toml")
            with open(path, "w") as f:
                f.write(text.replace("seed = 2024", f"seed = {sd}"))
            per.append(phase_breakdown(rigd, text, path, os.path.join(d, "phase.csv"), sets))
        agg = {}
        for k in PHASES:
            m = sum(p["phases"][k]["m"] for p in per)
            agg[k] = {"distance_pct": 100.0 * m / sum(p["sprayed_m"] for p in per),
                      "off_rate_pct": sum(100.0 * p["phases"][k]["off_m"] / p["sprayed_m"] for p in per) / len(per),
                      "speed_error_mean_pct": sum(p["phases"][k]["err"] for p in per) / m if m else 0.0,
                      "speed_error_rms_pct": (sum(p["phases"][k]["err2"] for p in per) / m) ** 0.5 if m else 0.0,
                      "dose_pct_mean": sum(p["phases"][k]["dose_pct"] for p in per) / len(per),
                      "dose_pct_max": max(p["phases"][k]["dose_pct"] for p in per)}
        ramps = {k: sum(100.0 * p["ramps"][k] / p["sprayed_m"] for p in per) / len(per) for k in per[0]["ramps"]}
        res[name] = {"phases": agg, "ramps": ramps,
                     "on_rate_trace_pct": sum(p["on_rate_trace_pct"] for p in per) / len(per),
                     "on_rate_report_pct": sum(p["on_rate_report_pct"] for p in per) / len(per),
                     "on_rate_report_min_pct": min(p["on_rate_report_pct"] for p in per)}
    names = list(res)
    print(f"\nWhere the off-rate distance accrues, wheel + GNSS ({label} seeds {seeds[0]}-{seeds[-1]}): "
          "off-rate % of the sprayed distance per phase, mean over the seeds (a column sums to 100 − on-rate); "
          "[the set point's speed error in that phase, mean / RMS % of the true speed]")
    print("| phase | share of distance | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for k in PHASES:
        print(f"| {k} | {res[names[0]]['phases'][k]['distance_pct']:.1f} | " + " | ".join(
            f"{res[n]['phases'][k]['off_rate_pct']:.2f} [{res[n]['phases'][k]['speed_error_mean_pct']:+.2f} / "
            f"{res[n]['phases'][k]['speed_error_rms_pct']:.2f}]" for n in names) + " |")
    print("| on-rate mean: trace (report) [report's min] | | " + " | ".join(
        f"{res[n]['on_rate_trace_pct']:.2f} ({res[n]['on_rate_report_pct']:.2f}) [{res[n]['on_rate_report_min_pct']:.1f}]"
        for n in names) + " |")
    print(f"\nThe dose by phase ({label} seeds): (volume applied - the target's) in that phase, % of the "
          "pass's target volume, mean [largest] over the seeds (a column's means sum to the trace's dose error)")
    print("| phase | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for k in PHASES:
        print(f"| {k} | " + " | ".join(f"{res[n]['phases'][k]['dose_pct_mean']:+.3f} [{res[n]['phases'][k]['dose_pct_max']:+.3f}]"
                                      for n in names) + " |")
    print("| sum of the means | " + " | ".join(f"{sum(res[n]['phases'][k]['dose_pct_mean'] for k in PHASES):+.3f}"
                                           for n in names) + " |")
    print(f"\nThe same per ramp ({label} seeds), the ramp and the second after it: off-rate % of the sprayed distance")
    print("| ramp | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for k in res[names[0]]["ramps"]:
        print(f"| {k} | " + " | ".join(f"{res[n]['ramps'][k]:.2f}" for n in names) + " |")
    return res


NOWHEEL = ["speed_fusion.wheel_sigma_mps=2", "speed_fusion.wheel_noise_tau_s=0", "speed_fusion.manoeuvre_nis=0",
           "speed_fusion.knot_llr=0"]
# The fusion as shipped before the knot test: a white jerk of the field pass's mean power.
NO_KNOT_TEST = ["speed_fusion.knot_llr=0", "speed_fusion.jerk_psd=0.106", "speed_fusion.manoeuvre_accel_mps2=0.6",
                "speed_fusion.setpoint_late_noise_mps=0.03"]
# The knots of the simulated profile told to the fusion (simulation only): the knot test's floor.
KNOTS_TOLD = ["speed_fusion.diagnosis_truth=knots"]


def phase_variants(texts, extra=()):
    """The shipped wheel + GNSS against the causes removed, wheel + radar and the ceiling."""
    g = texts["gnss"]
    return {"wheel + GNSS (shipped)": (g, []), **dict(extra),
            "without the knot test": (g, NO_KNOT_TEST),
            "the knots told": (g, KNOTS_TOLD),
            # One part of the set point's speed from the truth, the rest as shipped (simulation
            # only, [speed_fusion] diagnosis_truth): what that part's error costs.
            "the lead on the true acceleration": (g, ["speed_fusion.diagnosis_truth=lead_accel"]),
            "the true speed, the lead on the fusion's": (g, ["speed_fusion.diagnosis_truth=speed"]),
            "GNSS without latency": each_cause_removed(g)["GNSS without latency"],
            "exact GNSS 0.15 s late, wheel unused": (g.replace("noise_mps = 0.02", "noise_mps = 0.0"),
                                                     NOWHEEL + ["speed_fusion.jerk_psd=30"]),
            "wheel + radar": (texts["radar"], []),
            "ceiling: no speed error": (exact(texts["radar"]), [])}


def knot_grid(r, g):
    """Wheel + GNSS over the knot test's settings, tuning seeds only. Chosen: the best mean on-rate
    whose worst dose is no worse than without the test; ties to the smaller jerk (the profile is
    straight between knots)."""
    import itertools
    print(f"Knot test grid, wheel + GNSS, tuning seeds 2024, 1001-{KNOT_GRID_SEEDS[-1]}: on-rate min / "
          "10th percentile / mean %, dose min .. max %")
    out = {}
    grid = [("without the knot test", NO_KNOT_TEST),
            # for a speed that wanders smoothly (docs/speed.md, Known limits): not candidates here
            ("the knot test on the white jerk (jerk_psd 0.106)", ["speed_fusion.jerk_psd=0.106"]),
            ("both models (wandering_jerk_psd 0.106)", ["speed_fusion.wandering_jerk_psd=0.106"])] + [
        (f"knot_llr {h}, jerk_psd {j}, setpoint_late_noise_mps {n}, manoeuvre_accel_mps2 {v}",
         [f"speed_fusion.knot_llr={h}", f"speed_fusion.jerk_psd={j}",
          f"speed_fusion.setpoint_late_noise_mps={n}", f"speed_fusion.manoeuvre_accel_mps2={v}"])
        for h, j, n, v in itertools.product((5, 6, 8, 10), (0.001, 0.003), (0.01, 0.02), (0.4, 0.6))]
    for name, sets in grid:
        rows = [row(r.run(g, s, sets)) for s in KNOT_GRID_SEEDS]
        sm = summary(rows)
        on = sorted(x["on_rate_pct"] for x in rows)
        p10 = on[len(on) // 10]
        out[name] = {**sm, "on_p10": p10}
        print(f"  {name}: {sm['on_min']:.1f} / {p10:.1f} / {sm['on_mean']:.2f}, "
              f"{sm['dose_min']:+.2f} .. {sm['dose_max']:+.2f}", flush=True)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--json", help="also write the figures here")
    ap.add_argument("--tuning", action="store_true", help="also print the tuning seeds' rows")
    ap.add_argument("--dropout", action="store_true", help="only the radar dropout's figures (≈ 20 s)")
    ap.add_argument("--knot-grid", action="store_true",
                    help="only the grid the knot test's settings were chosen on (tuning seeds 2024, 1001-1024, ≈ 1 min)")
    ap.add_argument("--phases", action="store_true",
                    help="only where the off-rate distance accrues, by phase of the pass (≈ 3 min)")
    a = ap.parse_args()
    check_rigd(a.rigd)
    with open(os.path.join(ROOT, CONFIG), "rb") as f:
        cfg = tomllib.load(f)
    ideal, _, v_min = ceiling_pct("config/scenarios/field-pass.toml", cfg["nozzles"]["p_min_bar"])
    texts = {k: read(f"field-pass-slip-{k}") for k in ("wheel", "radar", "gnss")}
    variants = [("wheel only", texts["wheel"], []), ("wheel + radar", texts["radar"], []),
                ("wheel + GNSS", texts["gnss"], []),
                # Derived from the simulator's model, not chosen on any seed (model_matched()).
                ("wheel + radar, model-matched", texts["radar"], sets_of(model_matched(texts["radar"]))),
                ("wheel + GNSS, model-matched", texts["gnss"], sets_of(model_matched(texts["gnss"]))),
                ("ceiling: no speed error", exact(texts["radar"]), [])]
    out = {"config": CONFIG, "tuning_seeds": list(TUNING_SEEDS), "held_out_seeds": list(HELD_OUT_SEEDS),
           "ideal_pressure_ceiling_on_rate_pct": ideal, "variants": {}}
    print(f"Field pass with wheel slip, {CONFIG} (simulated time; figures from the true ground speed)")
    print(f"Ideal-pressure ceiling: {ideal:.1f} % on-rate (below {v_min:.2f} m/s the 1 bar floor over-doses)")
    print("Model-matched [speed_fusion] (derived from the simulator's model, model_matched()): GNSS "
          + " ".join(f"{k}={v:.4g}" for k, v in model_matched(texts["gnss"]).items()) + "\n")
    with tempfile.TemporaryDirectory() as d:
        r = Runner(a.rigd, d)
        if a.knot_grid:
            out = {"knot_grid": knot_grid(r, texts["gnss"])}
            if a.json:
                with open(a.json, "w") as f:
                    json.dump(out, f, indent=2)
            return
        if a.phases:
            out = {"phases": {label: phase_block(a.rigd, d, phase_variants(texts), seeds, label)
                              for label, seeds in [("tuning", TUNING_SEEDS), ("held-out", HELD_OUT_SEEDS)]}}
            if a.json:
                with open(a.json, "w") as f:
                    json.dump(out, f, indent=2)
            return
        if a.dropout:
            dtext = read("field-pass-radar-dropout")
            out = {"radar_dropout": {label: dropout_block(r, dtext, label, seeds) for label, seeds in
                                     [("tuning", TUNING_SEEDS), ("held-out", HELD_OUT_SEEDS)]}}
            if a.json:
                with open(a.json, "w") as f:
                    json.dump(out, f, indent=2)
            return
        seed_sets = [("held-out", HELD_OUT_SEEDS)] + ([("tuning", TUNING_SEEDS)] if a.tuning else [])
        for label, seeds in seed_sets:
            print(f"{label} seeds {seeds[0]}-{seeds[-1]}: dose % / on-rate % per seed "
                  f"(targets: dose within +/-{DOSE_MAX:g} %, on-rate >= {ON_MIN:g} % every seed, "
                  f">= {ON_MEAN_MIN:g} % mean)\n")
            print("| speed | " + " | ".join(f"{s}" for s in seeds) +
                  " | worst dose | min / mean on-rate | set-point speed error mean / p95 | fused speed error RMS / p95 |")
            print("|---|" + "---|" * (len(seeds) + 4))
            block = {}
            for name, text, sets in variants:
                rows = [{"seed": s, **row(r.run(text, s, sets))} for s in seeds]
                block[name] = {"rows": rows, "summary": summary(rows)}
                sm = block[name]["summary"]
                cells = [f"{x['dose_error_pct']:+.2f} / {x['on_rate_pct']:.1f}" for x in rows]
                print(f"| {name} | " + " | ".join(cells) +
                      f" | {sm['dose_worst_abs']:.2f} | {sm['on_min']:.1f} / {sm['on_mean']:.1f} | "
                      f"{sm['speed_error_mean']:+.2f} / {sm['speed_error_p95_mean']:.2f} | "
                      f"{pair(sm['fused_error_rms_mean'], sm['fused_error_p95_mean'])} |")
            out["variants"][label] = block
            slip = [x["slip_pct"] for x in block["wheel only"]["rows"]]
            print(f"\n  wheel slip (wheel vs true, incl. calibration): {min(slip):.1f}-{max(slip):.1f} %, "
                  f"mean {sum(slip) / len(slip):.1f} %")
            for name in ("wheel + radar", "wheel + GNSS", "wheel + GNSS, model-matched"):
                print(f"  {name}: {passes(block[name]['rows'])} the targets")
            print()
        # Which estimator (tuning seeds only: nothing is judged on the held-out ones here). Per
        # variant the fusion's own error (before the set point's filter and lead) and the on-rate.
        g = texts["gnss"]
        nowheel = NOWHEEL
        exact_late = (g.replace("noise_mps = 0.02", "noise_mps = 0.0"), nowheel + ["speed_fusion.jerk_psd=30"])
        estimators = {
            "GNSS alone, raw (its latency not compensated)": (
                g, nowheel + ["speed_fusion.jerk_psd=3", "speed_fusion.machine_selected_latency_s=0"]),
            "GNSS alone, constant-acceleration predictor over its latency": (
                g, nowheel + ["speed_fusion.jerk_psd=3"]),
            "fusion, white wheel noise, no manoeuvre gate, jerk_psd 0.03": (
                g, ["speed_fusion.jerk_psd=0.03", "speed_fusion.wheel_noise_tau_s=0",
                    "speed_fusion.manoeuvre_nis=0", "speed_fusion.setpoint_late_noise_mps=0.01"]),
            "fusion, with the manoeuvre gate (nis 5, 0.6 m/s^2)": (g, ["speed_fusion.manoeuvre_nis=5"]),
            "fusion, the set point's lead on its own filter's acceleration": (
                g, ["speed_fusion.setpoint_lead_on_fusion_accel=false"]),
            "fusion, wheel sigma 0.06 m/s, tau 0.2 s, jerk_psd 0.2, the gate, lead on the filter's acceleration": (
                g, ["speed_fusion.wheel_sigma_mps=0.06", "speed_fusion.wheel_noise_tau_s=0.2",
                    "speed_fusion.jerk_psd=0.2", "speed_fusion.manoeuvre_nis=5",
                    "speed_fusion.setpoint_lead_on_fusion_accel=false"]),
            "fusion, the wheel not bridging the latency": (g, ["speed_fusion.wheel_bridges_latency=false"]),
            "fusion without the knot test (white jerk 0.106; shipped before)": (g, NO_KNOT_TEST),
            "fusion (shipped)": (g, []),
            "floor: the profile's knots told to the fusion (diagnosis_truth knots)": (g, KNOTS_TOLD),
            "fusion, model-matched (derived from the simulator's model)": (g, sets_of(model_matched(g))),
            "floor: exact GNSS 0.15 s late, wheel unused": exact_late,
            **{"floor: " + k: v for k, v in each_cause_removed(g).items()},
        }
        print(f"Wheel + GNSS estimators, tuning seeds {TUNING_SEEDS[0]}, {TUNING_SEEDS[1]}-{TUNING_SEEDS[-1]}: "
              "fused speed error RMS / p95 % (from the true speed, before the set point's filter), "
              "on-rate min / mean %, worst dose %")
        out["estimators_tuning"] = {}
        for name, sm in each_summary(r, estimators, TUNING_SEEDS):
            out["estimators_tuning"][name] = sm
            print(f"  {name}: {pair(sm['fused_error_rms_mean'], sm['fused_error_p95_mean'])}, "
                  f"{sm['on_min']:.1f} / {sm['on_mean']:.1f}, {sm['dose_worst_abs']:.2f}")
        print()
        # What limits the GNSS: its latency and its noise, each removed in turn (held-out seeds).
        g = texts["gnss"]
        causes = each_cause_removed(g)
        floors = {
            "without the knot test (shipped before)": (g, NO_KNOT_TEST),
            "the profile's knots told to the fusion": (g, KNOTS_TOLD),
            "GNSS without latency": causes["GNSS without latency"],
            "GNSS without noise": causes["GNSS without noise"],
            # The latency's own cost: the ground speed exact but 0.15 s late, the wheel not used,
            # extrapolated over the latency by its own slope (jerk_psd 30: the best of 0.03-100 on
            # the tuning seeds). The wheel could only beat this by seeing a ramp's start within
            # 0.15 s through its soil noise, whose slope reaches 1 m/s^2 between 0.2-s draws.
            "exact ground speed 0.15 s late, wheel unused": exact_late,
            "wheel without soil noise": causes["wheel without soil noise"],
        }
        print("What the GNSS speed costs (held-out seeds): on-rate min / mean, worst dose, fused speed error RMS / p95")
        out["gnss_floor"] = {}
        for name, sm in each_summary(r, floors, HELD_OUT_SEEDS):
            out["gnss_floor"][name] = sm
            print(f"  {name}: {sm['on_min']:.1f} / {sm['on_mean']:.1f} %, {sm['dose_worst_abs']:.2f} %, "
                  f"{pair(sm['fused_error_rms_mean'], sm['fused_error_p95_mean'])} %")
        # Events: radar dropout 5 s, wheel spin 30 % for 2 s (held-out seeds).
        dtext = read("field-pass-radar-dropout")
        out["radar_dropout"] = {}
        for label, seeds in [("tuning", TUNING_SEEDS), ("held-out", HELD_OUT_SEEDS)]:
            out["radar_dropout"][label] = dropout_block(r, dtext, label, seeds)
        # The silence's predictor acts only while the ground source is silent: every other
        # scenario's report is the same with it off.
        same = []
        for name in ("field-pass-slip-radar", "field-pass-slip-gnss", "field-pass-wheel-spin", "wheel-calibration"):
            t = read(name)
            n = sum(figures(r.run(t, s)) == figures(r.run(t, s, [HOLD])) for s in HELD_OUT_SEEDS)
            same.append(f"{name} {n} of {len(HELD_OUT_SEEDS)}")
        out["unchanged_without_silence"] = same
        print("  figures identical with the silence's predictor off (held-out seeds): " + ", ".join(same))
        print("\nWheel spin, 30 % for 2 s at 12 s (held-out seeds): disagreement raised, largest "
              "set-point speed error % in the spin")
        spin = [row(r.run(read("field-pass-wheel-spin"), s)) for s in HELD_OUT_SEEDS]
        ws = [x["windows"][0] for x in spin]
        out["wheel_spin"] = ws
        print("  " + ", ".join(f"{'raised' if w['disagreement'] else 'NOT raised'} {w['max_speed_error_pct']:.2f}"
                               for w in ws))
        print("\nWheel calibration learnt on a 115 m straight run at 2 m/s with GNSS (simulated 1.015):")
        # Per seed, the same run without the soil noise, and without the GNSS's noise too: the
        # differences are what each noise alone put into the distances, the floor of any
        # distance-ratio estimate over that run; what is left without either is the estimator's.
        cal, parts, dist = [], [], []
        calib = read("wheel-calibration")
        no_soil = calib.replace("soil_noise_mps = 0.1", "soil_noise_mps = 0.0")
        no_noise = no_soil.replace("noise_mps = 0.02", "noise_mps = 0.0")
        for s in HELD_OUT_SEEDS:
            e = []
            for text in (calib, no_soil, no_noise):
                c = r.run(text, s)["speed"]["wheel_calibration_learnt"]
                e.append(100.0 * (c["factor"] / 1.015 - 1.0))
                if text is calib:
                    dist.append(c["ground_distance_m"])
            cal.append(e[0])
            parts.append((e[0] - e[1], e[1] - e[2], e[2]))  # soil noise, GNSS noise, estimator
        # The soil noise (+/-0.1 m/s uniform, linear between draws 0.2 s apart) integrates into the
        # wheel distance: sigma = A * T * sqrt(K / 3) over K = (d / v) / T segments.
        d_m = sum(dist) / len(dist)
        sigma_pct = 100.0 * 0.1 * 0.2 * ((d_m / 2.0) / 0.2 / 3.0) ** 0.5 / d_m
        out["calibration"] = [{"seed": s, "error_pct": x, "soil_noise_pct": p[0], "gnss_noise_pct": p[1],
                               "without_noise_pct": p[2]} for s, x, p in zip(HELD_OUT_SEEDS, cal, parts)]
        out["calibration_error_pct"] = cal
        out["calibration_floor_sigma_pct"] = sigma_pct
        print("  seed: error % [floor: the soil noise's part + the GNSS noise's part]")
        print("  " + ", ".join(f"{s}: {x:+.3f} [{p[0] + p[1]:+.3f} = {p[0]:+.3f} {p[1]:+.3f}]"
                               for s, x, p in zip(HELD_OUT_SEEDS, cal, parts)))
        floor_out = [s for s, p in zip(HELD_OUT_SEEDS, parts) if abs(p[0] + p[1]) > 0.3]
        own = [p[2] for p in parts]
        print(f"  worst {max(abs(x) for x in cal):.3f} % (target 0.3 %), "
              f"{sum(abs(x) > 0.3 for x in cal)} of {len(cal)} beyond; the noises alone beyond 0.3 %: seeds "
              + (", ".join(str(s) for s in floor_out) or "none") +
              f"; without either noise {min(own):+.3f} .. {max(own):+.3f} % (the estimator's own error)")
        print(f"  floor: the soil noise over the {d_m:.0f} m counted (at constant speed) is 1 sigma = "
              f"{sigma_pct:.2f} % of the distance; it falls as 1/sqrt(distance): 300 m, "
              f"{sigma_pct * (d_m / 300.0) ** 0.5:.2f} %")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
