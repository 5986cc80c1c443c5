#!/usr/bin/python3
"""Draw a job's as-applied map from its GeoPackage: each section-interval polygon coloured by its
applied rate, with the job record's summary beside it.

Usage: plot_record.py JOB.gpkg OUT.png [--job JOB_ID]
Runs under Debian's /usr/bin/python3 (python3-matplotlib); reads the file with sqlite3 directly.
"""
import argparse
import json
import sqlite3
import struct

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

ENVELOPE_BYTES = {0: 0, 1: 32, 2: 48, 3: 48, 4: 64}


def polygon_ring(blob):
    """Outer ring of a GeoPackage POLYGON blob (little-endian WKB, as the record writes it)."""
    o = 8 + ENVELOPE_BYTES[(blob[3] >> 1) & 7]
    _, gtype, nrings, npts = struct.unpack_from("<BIII", blob, o)
    if gtype != 3 or nrings < 1:
        return []
    return list(struct.iter_unpack("<dd", blob[o + 13:o + 13 + 16 * npts]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gpkg")
    ap.add_argument("out")
    ap.add_argument("--job")
    a = ap.parse_args()
    db = sqlite3.connect(f"file:{a.gpkg}?mode=ro", uri=True)
    job = a.job or db.execute("SELECT job_id FROM as_applied LIMIT 1").fetchone()[0]
    rows = db.execute("SELECT geom, applied_rate_lpha FROM as_applied WHERE job_id = ?", (job,)).fetchall()
    rec = db.execute("SELECT record_json FROM job_record WHERE job_id = ?", (job,)).fetchone()
    polys = [polygon_ring(g) for g, _ in rows]
    x0 = min(p[0] for r in polys for p in r)
    y0 = min(p[1] for r in polys for p in r)
    polys = [[(x - x0, y - y0) for x, y in r] for r in polys]
    rates = [r for _, r in rows]

    fig, (ax, tx) = plt.subplots(1, 2, figsize=(12, 6), gridspec_kw={"width_ratios": [3, 1.4]})
    pc = PolyCollection(polys, array=rates, cmap="viridis", edgecolors="none")
    ax.add_collection(pc)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(f"as-applied: {job} ({len(rows)} records)")
    fig.colorbar(pc, ax=ax, label="applied rate [L/ha]", shrink=0.8)
    tx.axis("off")
    if rec:
        j = json.loads(rec[0])
        bbch = j["crop"]["bbch"]
        lines = [
            f"field      {j['field_name']}",
            f"operator   {j['operator']}",
            f"product    {j['product']['name']}",
            f"auth. no.  {j['product']['authorisation_number']}",
            f"crop       {j['crop']['eppo_code']}" + (f", BBCH {bbch}" if bbch is not None else ""),
            f"start      {j['start']}",
            f"end        {j['end']}",
            f"treated    {j['treated_area_ha']:.4f} ha",
            f"volume     {j['volume_l']:.1f} L",
            f"product    {j['product_quantity']['amount']:.2f} {j['product_quantity']['unit']}",
            f"rate       {j['applied_rate_lpha']['mean']:.1f} L/ha "
            f"({j['applied_rate_lpha']['min']:.1f}-{j['applied_rate_lpha']['max']:.1f})",
            f"target     {j['dose']['target_rate_lpha']:.0f} L/ha",
            f"faults     {len(j['faults'])}",
        ]
        tx.text(0, 1, "job record (EU 2023/564)\n\n" + "\n".join(lines), va="top", family="monospace", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)


if __name__ == "__main__":
    main()
