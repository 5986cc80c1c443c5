"""What the report scripts share: where spray-rigd is, and one simulated-time run of it."""
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# tools/test-all.sh and tools/main-job.sh build into ./build; SPRAY_RIGD overrides.
DEFAULT_RIGD = os.environ.get("SPRAY_RIGD", os.path.join(ROOT, "build", "daemon", "spray-rigd"))


def add_rigd_argument(parser):
    parser.add_argument("--rigd", default=DEFAULT_RIGD,
                        help="spray-rigd binary (default: build/daemon/spray-rigd, or $SPRAY_RIGD)")


def check_rigd(rigd):
    if not os.access(rigd, os.X_OK):
        sys.exit(f"spray-rigd not found or not executable: {rigd} (build it, or use --rigd)")


def run_rigd(rigd, config, scenario, controller=None, sets=(), seed=None, csv_path=None):
    """Runs spray-rigd --sim in simulated time and returns its JSON report."""
    with tempfile.TemporaryDirectory() as d:
        report = os.path.join(d, "r.json")
        cmd = [rigd, "--config", config, "--sim", "--scenario", scenario, "--report", report,
               "--quiet"]
        if controller:
            cmd += ["--controller", controller]
        for s in list(sets) + ([f"sim.seed={seed}"] if seed is not None else []):
            cmd += ["--set", s]
        if csv_path:
            cmd += ["--telemetry-csv", csv_path]
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"spray-rigd failed ({' '.join(cmd)}):\n{p.stderr}")
        with open(report) as f:
            return json.load(f)


def fmt(v, spec):
    """A figure, or "never" for a step that did not settle."""
    return "never" if v is None else format(v, spec)
