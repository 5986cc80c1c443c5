#!/usr/bin/python3
"""Turn a spray-rigd / spray-telemetry CSV into a PNG: set point, pressure, valve command, speed.

Usage: plot_telemetry.py TELEMETRY.csv OUT.png [--title TEXT]
Runs under Debian's /usr/bin/python3 (python3-matplotlib).
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    cols = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or "t_s" not in reader.fieldnames:
            sys.exit(f"{path}: not a telemetry CSV (no t_s column)")
        for name in reader.fieldnames:
            cols[name] = []
        for row in reader:
            for name in reader.fieldnames:
                v = row[name]
                try:
                    cols[name].append(float(v))
                except (TypeError, ValueError):
                    cols[name].append(v)
    if not cols["t_s"]:
        sys.exit(f"{path}: no rows")
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default=None)
    args = ap.parse_args()
    c = load(args.csv)
    t = c["t_s"]
    fig, (ax_p, ax_u, ax_v) = plt.subplots(3, 1, sharex=True, figsize=(11, 8),
                                           gridspec_kw={"height_ratios": [3, 1.4, 1.4]})
    ax_p.plot(t, c["p_raw_bar"], color="0.8", lw=0.5, label="measured (raw)")
    ax_p.plot(t, c["p_filt_bar"], color="tab:blue", lw=0.8, label="measured (filtered)")
    if "p_true_bar" in c and any(v >= 0 for v in c["p_true_bar"] if isinstance(v, float)):
        ax_p.plot(t, c["p_true_bar"], color="tab:green", lw=1.0, label="true (simulator)")
    ax_p.plot(t, c["p_set_bar"], color="k", lw=1.2, ls="--", label="set point")
    ax_p.set_ylabel("pressure [bar]")
    ax_p.legend(loc="upper right", fontsize=8)
    ax_p.grid(alpha=0.3)
    ax_u.plot(t, c["valve_cmd_v"], color="tab:red", lw=0.7)
    ax_u.set_ylabel("valve cmd [V]")
    ax_u.grid(alpha=0.3)
    ax_v.plot(t, c["speed_mps"], color="0.6", lw=0.6, label="wheel speed")
    ax_v.plot(t, c["speed_filt_mps"], color="tab:purple", lw=1.0, label="filtered")
    ax_v.set_ylabel("speed [m/s]")
    ax_v.set_xlabel("time [s]")
    ax_v.legend(loc="upper right", fontsize=8)
    ax_v.grid(alpha=0.3)
    title = args.title
    if title is None and "controller" in c and c["controller"]:
        title = f"controller: {c['controller'][0]}"
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(args.png, dpi=110)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
