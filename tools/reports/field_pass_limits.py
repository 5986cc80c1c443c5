#!/usr/bin/python3
"""Field pass: what limits the total variation and the on-rate distance (issue 8).

The targets are total variation <= 40 V/s and on-rate distance >= 92 %. The shipped default
misses both (README "Known limits"). This report shows why, on the same model:

1. The ceiling: with the pressure exactly at the rate's pressure wherever the nozzle window
   allows it, the only off-rate metres are where the vehicle is slower than the 1 bar floor's
   speed (start and stop). The ceiling is computed from the scenario's speed profile.
2. The speed estimate against the wheel slip: every setting of the speed play and of the Kalman
   filter's jerk density in the sweep trades one figure for the other. Smoothing the slip (a wider
   play, a smaller jerk density) rests the valve but lags the ramps. Following the ramps lets
   the slip through to the set point, and then the valve. Each row is one spray-rigd run.
3. What would change it: the same default on the same pass without the slip noise (a radar or
   GNSS speed, ISO 11783-7 ground-based speed, instead of the wheel's) meets both.

  /usr/bin/python3 tools/reports/field_pass_limits.py [--rigd BUILD/daemon/spray-rigd] [--json out.json]
"""
import argparse
import json
import os
import tempfile
import tomllib

from spray_reports import ROOT, add_rigd_argument, check_rigd, run_rigd

CONFIG = "config/rig-a.toml"
FIELD = "config/scenarios/field-pass.toml"
TV_MAX, ON_RATE_MIN = 40.0, 92.0


def ceiling_pct(scenario, p_floor_bar, band=0.05):
    """On-rate distance with an ideal pressure: off only below the 1 bar floor's speed."""
    with open(os.path.join(ROOT, scenario), "rb") as f:
        s = tomllib.load(f)
    pts = [(p["t_s"], p["mps"]) for p in s["vehicle"]["speed"]]
    with open(os.path.join(ROOT, CONFIG), "rb") as f:
        cfg = tomllib.load(f)
    rate = s["events"]["target_rate"][0]["l_per_ha"]
    noz = cfg["nozzles"]
    q_ref = {"01": 0.4, "015": 0.6, "02": 0.8, "025": 1.0, "03": 1.2, "04": 1.6, "05": 2.0}[noz["iso_size"]]
    q_floor = q_ref * (p_floor_bar / 3.0) ** 0.5
    # applied rate at the floor, q·1e4/(60·v·s), is within +band of the target above v_min
    v_min = q_floor * 1e4 / (60.0 * noz["spacing_m"] * rate * (1.0 + band))
    total = off = 0.0
    dt = 1e-3
    t, t_end = 0.0, s["scenario"]["duration_s"]
    while t < t_end:
        v = pts[-1][1]
        for (t0, v0), (t1, v1) in zip(pts, pts[1:]):
            if t0 <= t <= t1:
                v = v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                break
        total += v * dt
        if 0.0 < v < v_min:
            off += v * dt
        t += dt
    return 100.0 * (1.0 - off / total), off, v_min


def figures(rep):
    c = rep["control"]
    return (c["on_rate_distance_pct"], c["actuator"]["total_variation_v_per_s"], c["dose_error_pct"],
            c["actuator"]["reversals_per_s"])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    add_rigd_argument(ap)
    ap.add_argument("--json", help="also write the figures here")
    a = ap.parse_args()
    check_rigd(a.rigd)
    with open(os.path.join(ROOT, CONFIG), "rb") as f:
        cfg = tomllib.load(f)
    sp = cfg["setpoint"]
    ceil, off_m, v_min = ceiling_pct(FIELD, cfg["nozzles"]["p_min_bar"])
    print(f"Field pass, {CONFIG} (simulated time, true pressure and speed)")
    print(f"Ceiling with an ideal pressure: {ceil:.1f} % on-rate ({off_m:.2f} m below {v_min:.2f} m/s, "
          f"where the {cfg['nozzles']['p_min_bar']:g} bar floor over-doses by more than 5 %)\n")
    print("| speed play m/s | Kalman jerk m²/s⁵ | wheel slip | on-rate % | TV V/s | dose % | reversals /s | meets both |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []

    def row(play, jerk, scenario, slip):
        rep = run_rigd(a.rigd, CONFIG, scenario, None,
                       [f"setpoint.speed_play_mps={play}", f"setpoint.speed_kalman_jerk_psd={jerk}"])
        on, tv, dose, rev = figures(rep)
        ok = on >= ON_RATE_MIN and tv <= TV_MAX
        shipped = play == sp["speed_play_mps"] and jerk == sp["speed_kalman_jerk_psd"] and slip == "±0.1 m/s"
        name = f"{play:g}" + (" (shipped)" if shipped else "")
        print(f"| {name} | {jerk:g} | {slip} | {on:.1f} | {tv:.1f} | {dose:+.2f} | {rev:.2f} | {'yes' if ok else 'no'} |")
        rows.append({"play_mps": play, "jerk_psd": jerk, "slip": slip, "on_rate_pct": on,
                     "total_variation_v_per_s": tv, "dose_error_pct": dose, "reversals_per_s": rev})
        return ok

    met_with_slip = False
    for play in (0.0, 0.03, sp["speed_play_mps"], 0.1):
        for jerk in (0.03, sp["speed_kalman_jerk_psd"], 0.3):
            met_with_slip |= row(play, jerk, FIELD, "±0.1 m/s")
    with tempfile.TemporaryDirectory() as d:
        with open(os.path.join(ROOT, FIELD)) as f:
            text = f.read()
        clean = os.path.join(d, "field-pass-no-slip.toml")
        with open(clean, "w") as f:
            f.write(text.replace("soil_noise_mps = 0.1", "soil_noise_mps = 0.0"))
        for play in (0.0, sp["speed_play_mps"]):
            row(play, sp["speed_kalman_jerk_psd"], clean, "none (radar/GNSS)")
    verdict = ("a setting in the sweep meets both targets" if met_with_slip
               else "no setting in the sweep meets both targets")
    print(f"\nWith the wheel's slip {verdict}. Without it (last rows) the same default shows what a "
          "ground-based speed source gives.")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"ceiling_pct": ceil, "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()
