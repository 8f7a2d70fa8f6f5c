"""The navigation filter's cost against the free-inertial run, end to end.

One hour at 200 Hz with the 15-state filter and 1 Hz fixes, beside the same run
free-inertial (the issue's target: under 3x).

Each figure is a fresh ``rins sim`` process (the real verb, rows and ``filter.csv`` written as
they are computed), best of ``--repeat``; the ratios are printed side by side::

    . tools/env.sh
    python benchmarks/bench_filter.py                    # 1 h, default scenario (MEMS RINS)
    python benchmarks/bench_filter.py --hours 0.25 --repeat 1
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

VARIANTS: dict[str, list[str]] = {
    "free inertial": [],
    "ekf 15, fixes 1 Hz": ["nav.filter=ekf", "nav.fix_rate_hz=1.0"],
    "ekf 21, fixes 1 Hz": ["nav.filter=ekf", "nav.filter_states=21", "nav.fix_rate_hz=1.0"],
}


def run(hours: float, sets: list[str], out: Path) -> float:
    """Wall time [s] of one ``rins sim``."""
    cmd = [sys.executable, "-m", "rins_nav.cli", "sim", "--params", "config/default.yaml",
           "--duration", str(hours * 3600.0), "--out", str(out), "--no-progress"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench_filter: rins sim failed: {proc.stderr.strip()}")
    return wall


def main(argv: list[str] | None = None) -> int:
    """Run every variant and print the times and ratios; returns 0."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=1.0, help="simulated hours (default 1)")
    p.add_argument("--repeat", type=int, default=2, help="best of N (default 2)")
    args = p.parse_args(argv)
    print(f"rins sim, default scenario (MEMS RINS, 200 Hz), {args.hours:g} h; best of "
          f"{args.repeat}")
    base = None
    with tempfile.TemporaryDirectory(prefix="rins-bench-filter-") as tmp:
        for name, sets in VARIANTS.items():
            wall = min(run(args.hours, sets, Path(tmp) / str(i))
                       for i in range(args.repeat))
            base = base or wall
            print(f"  {name:20s} {wall:7.1f} s   {wall / base:5.2f}x free inertial")
    return 0


if __name__ == "__main__":
    sys.exit(main())
