#!/usr/bin/python3
"""Field pass: what limits the on-rate distance (issue 8), on the same model.

The targets are dose within +/-1 %, on-rate distance >= 92 %, reversals <= 5 /s and total
variation <= 40 V/s. The shipped default meets all of them except the on-rate distance
(docs/results.md, "Known limits"). This report shows why:

1. The ceiling. With the pressure exactly at the rate's pressure wherever the nozzle window
   allows it, the only off-rate metres are where the vehicle is slower than the 1 bar floor's
   speed (start and stop). It is computed from the scenario's speed profile.
2. The wheel slip decides the rest. The same pass is run with six soil-noise seeds (the shipped
   one is 2024), for the shipped speed estimator and for its alternatives:
   - one Kalman filter instead of two models (speed_steady_q = 0);
   - more preview while speeding up (speed_lead_s);
   - no speed play.
   On-rate moves by +/-2 % from seed to seed, more than any setting moves it. The settings that
   raise it do so by over-dosing, or by driving the valve more.
   Twelve more seeds (6-17), never used to choose a setting, show how far the shipped seed's
   figures carry over.
3. What would change it. The same default on the same pass without the slip: a radar or GNSS
   speed, ISO 11783-7 ground-based speed, instead of the wheel's.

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
    return {"on_rate_pct": c["on_rate_distance_pct"],
            "total_variation_v_per_s": c["actuator"]["total_variation_v_per_s"],
            "dose_error_pct": c["dose_error_pct"], "reversals_per_s": c["actuator"]["reversals_per_s"]}


def seed_scenario(d, text, seed):
    """The field pass with another soil-noise seed, written into d."""
    path = os.path.join(d, f"field-pass-seed-{seed}.toml")
    with open(path, "w") as f:
        f.write(text.replace("seed = 2024", f"seed = {seed}"))
    return path


SEEDS = (2024, 1, 2, 3, 4, 5)
HELD_OUT_SEEDS = tuple(range(6, 18))  # never used to choose a setting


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
    with open(os.path.join(ROOT, FIELD)) as f:
        text = f.read()
    variants = [
        ("shipped", []),
        ("one Kalman filter (speed_steady_q = 0)", ["setpoint.speed_steady_q=0"]),
        ("speed_lead_s 0.15", ["setpoint.speed_lead_s=0.15"]),
        ("speed_lead_s 0.2", ["setpoint.speed_lead_s=0.2"]),
        ("no speed play", ["setpoint.speed_play_mps=0"]),
    ]
    out = {"ceiling_pct": ceil, "seeds": list(SEEDS), "variants": {}}
    print("on-rate % / total variation V/s / dose % per soil-noise seed (target: >= 92 / <= 40 / +/-1)\n")
    print("| speed estimator | " + " | ".join(f"seed {s}" for s in SEEDS) + " | mean on-rate | worst TV | worst dose |")
    print("|---|" + "---|" * (len(SEEDS) + 3))
    with tempfile.TemporaryDirectory() as d:
        paths = {s: seed_scenario(d, text, s) for s in SEEDS}
        for name, sets in variants:
            rows = [{"seed": s, **figures(run_rigd(a.rigd, CONFIG, paths[s], None, sets))} for s in SEEDS]
            out["variants"][name] = rows
            cells = [f"{r['on_rate_pct']:.1f} / {r['total_variation_v_per_s']:.0f} / {r['dose_error_pct']:+.2f}"
                     for r in rows]
            mean_on = sum(r["on_rate_pct"] for r in rows) / len(rows)
            worst_tv = max(r["total_variation_v_per_s"] for r in rows)
            worst_dose = max(abs(r["dose_error_pct"]) for r in rows)
            print(f"| {name} | " + " | ".join(cells) + f" | {mean_on:.2f} | {worst_tv:.1f} | {worst_dose:.2f} |")
        print(f"\nHeld-out soil seeds {HELD_OUT_SEEDS[0]}-{HELD_OUT_SEEDS[-1]} (never used to choose a "
              "setting), shipped default: on-rate % / total variation V/s / dose %")
        held = []
        for s in HELD_OUT_SEEDS:
            r = {"seed": s, **figures(run_rigd(a.rigd, CONFIG, seed_scenario(d, text, s), None, []))}
            held.append(r)
            print(f"  seed {s:2d}: {r['on_rate_pct']:.1f} / {r['total_variation_v_per_s']:.1f} / "
                  f"{r['dose_error_pct']:+.2f}")
        out["held_out_seeds"] = held
        ons = [r["on_rate_pct"] for r in held]
        doses = [r["dose_error_pct"] for r in held]
        print(f"  on-rate {min(ons):.1f}-{max(ons):.1f} %, mean {sum(ons) / len(ons):.1f} %; dose "
              f"{min(doses):+.2f} to {max(doses):+.2f} %, {sum(abs(x) > 1.0 for x in doses)} of "
              f"{len(doses)} beyond +/-1 %")
        clean = os.path.join(d, "field-pass-no-slip.toml")
        with open(clean, "w") as f:
            f.write(text.replace("soil_noise_mps = 0.1", "soil_noise_mps = 0.0"))
        print("\nWithout the wheel slip (soil_noise_mps = 0: a ground-based speed source):")
        for name, sets in (("shipped", []),
                           ("for a ground speed: no play, one Kalman filter",
                            ["setpoint.speed_play_mps=0", "setpoint.speed_steady_q=0"])):
            r = out[f"no slip, {name}"] = figures(run_rigd(a.rigd, CONFIG, clean, None, sets))
            print(f"  {name}: on-rate {r['on_rate_pct']:.1f} %, total variation "
                  f"{r['total_variation_v_per_s']:.1f} V/s, dose {r['dose_error_pct']:+.2f} %, "
                  f"reversals {r['reversals_per_s']:.2f} /s")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
