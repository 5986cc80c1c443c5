#!/usr/bin/python3
"""Map of a field job run (spray-rigd --sim --job ... --field-map MAP.json --report REPORT.json):
zones (rate), the as-applied rate under each section, overlap, skip and outside marked, with the
report's field figures and their floors in the title. Usage: plot_field_job.py MAP.json REPORT.json OUT.png"""
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Polygon as Patch

m = json.load(open(sys.argv[1]))
rep = json.load(open(sys.argv[2]))["field"]
fig, axes = plt.subplots(1, 2, figsize=(16, 7.5), sharex=True, sharey=True)
cmap = plt.get_cmap("viridis")
rates = [z["rate_lpha"] for z in m.get("zones", []) if z["rate_lpha"] > 0]
lo, hi = (min(rates), max(rates)) if rates else (0, 1)
norm = matplotlib.colors.Normalize(vmin=lo * 0.9, vmax=hi * 1.1)

def outline(ax):
    for r in m["boundary"]:
        ax.add_patch(Patch(r, closed=True, fill=False, ec="k", lw=1.2))
    for r in m.get("holes", []):
        ax.add_patch(Patch(r, closed=True, fill=True, fc="lightblue", ec="k", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlabel("east, m (local UTM frame)")

ax = axes[0]
for z in m.get("zones", []):
    fc = "lightgrey" if z["rate_lpha"] <= 0 else cmap(norm(z["rate_lpha"]))
    ax.add_patch(Patch(z["ring"], closed=True, fc=fc, ec="none", alpha=0.55))
    xs = [p[0] for p in z["ring"]]; ys = [p[1] for p in z["ring"]]
outline(ax)
for leg in m.get("route", []):
    ax.plot([p[0] for p in leg], [p[1] for p in leg], "-", color="0.3", lw=0.5)
ax.set_ylabel("north, m")
ax.set_title("prescription (grey: 0 L/ha buffer) and route")
b = m["boundary"][0]
ax.set_xlim(min(p[0] for p in b) - 15, max(p[0] for p in b) + 15)
ax.set_ylim(min(p[1] for p in b) - 15, max(p[1] for p in b) + 15)

ax = axes[1]
a = m["applied"]
sc = ax.scatter([p[0] for p in a], [p[1] for p in a], c=[p[2] for p in a], s=1.5, cmap=cmap, norm=norm, lw=0)
for key, col, lab in (("overlap", "red", "overlap"), ("skip", "orange", "skip"), ("outside", "magenta", "outside / 0-rate")):
    pts = m.get(key, [])
    if pts:
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=0.6, c=col, lw=0, label=f"{lab}")
outline(ax)
ax.legend(loc="upper right", markerscale=8, fontsize=8)
fig.colorbar(sc, ax=axes, shrink=0.8, label="L/ha (zones; as applied)")
sw = rep.get("switch_error_m", {})
s28 = sw.get("2.8", {})
ax.set_title(f"as applied: overlap {rep['overlap_pct']:.2f} % (floor {rep['floor']['overlap_pct']:.2f}), "
             f"skip {rep['skip_pct']:.2f} % (floor {rep['floor']['skip_pct']:.2f}), outside {rep['outside_pct']:.3f} %\n"
             f"switch error at 2.8 m/s p50/p95/max {s28.get('p50', float('nan')):.2f}/{s28.get('p95', float('nan')):.2f}/"
             f"{s28.get('max', float('nan')):.2f} m; volume {rep['volume_l']:.0f} L vs prescribed {rep['prescribed_volume_l']:.0f} L",
             fontsize=9)
fig.suptitle(f"field job {rep['job']}: {rep['field_area_ha']:.2f} ha, RTK {rep['gnss']['noise_m'] * 100:.0f} cm at {rep['gnss']['rate_hz']:.0f} Hz")
fig.savefig(sys.argv[3], dpi=110)
print("wrote", sys.argv[3])
