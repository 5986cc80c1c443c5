#!/usr/bin/python3
"""The record's cost: records per second the GeoPackage writer sustains, the file's size per
hectare and per hour, and the writer's CPU, at 64 sections (one nozzle each, 0.5 m, a 32 m boom).

spray-record runs one hour of the synthetic field job unpaced (the writer goes as fast as it can,
committing one transaction per 1 s interval with synchronous=FULL, as in the field), then the same
job paced at 10x real time, where the writer's CPU is what it costs beside the loop.

  /usr/bin/python3 tools/reports/record_cost.py [--tool BUILD/tools/spray_record/spray-record] [--json out.json]
"""
import argparse
import json
import os
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
JOB = os.path.join(ROOT, "config/jobs/demo-job.toml")


def run(tool, gpkg, duration, speedup):
    out = subprocess.run([tool, "run", "--job", JOB, "--gpkg", gpkg, "--sections", "64", "--boom-width", "32",
                          "--nozzles-per-section", "1", "--duration", str(duration), "--speedup", str(speedup)],
                         check=True, capture_output=True, text=True).stdout
    stats = json.loads(next(l for l in out.splitlines() if l.startswith("stats "))[6:])
    stats["file_bytes"] = os.path.getsize(gpkg)
    return stats


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tool", default=os.path.join(ROOT, "build/tools/spray_record/spray-record"))
    ap.add_argument("--json")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        fast = run(a.tool, os.path.join(d, "unpaced.gpkg"), 3600, 0)
        paced = run(a.tool, os.path.join(d, "paced.gpkg"), 600, 10)
    hours = fast["stream_s"] / 3600.0
    need = fast["records_written"] / fast["stream_s"]  # records per second of field work
    rows = {
        "records_per_s_sustained": fast["records_per_s_wall"],
        "records_per_s_needed": need,
        "headroom": fast["records_per_s_wall"] / need,
        "records_per_hour": fast["records_written"] / hours,
        "treated_ha_per_hour": fast["treated_area_ha"] / hours,
        "gpkg_mb_per_hour": fast["file_bytes"] / 1e6 / hours,
        "gpkg_mb_per_ha": fast["file_bytes"] / 1e6 / fast["treated_area_ha"],
        "writer_cpu_pct_paced": paced["writer_cpu_pct_of_stream"],
        "writer_cpu_us_per_record": 1e6 * fast["writer_cpu_s"] / fast["records_written"],
        "finish_job_cpu_s_per_hour": fast["finish_job_cpu_s"] / hours,
        "dropped_samples_paced": paced["dropped_samples"],
    }
    print("record cost at 64 sections (32 m boom, 2.8 m/s, 1 s intervals, synchronous=FULL)")
    for k, v in rows.items():
        print(f"  {k:28s} {v:12.3f}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"unpaced": fast, "paced": paced, "figures": rows}, f, indent=2)


if __name__ == "__main__":
    main()
