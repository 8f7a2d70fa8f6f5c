"""Long runs in constant memory: ``rins sim`` time and peak resident memory against duration.

Each duration runs as a fresh ``rins sim`` process (the real verb: rows written to
``errors.csv`` as they are computed), so the peak resident set size of that process is the
run's; the figures are printed side by side with the cost per simulated hour, which should
not grow with the duration, and the CPU time of the process (both threads; on a shared
machine the wall time depends on what else runs, the CPU time much less)::

    . tools/env.sh
    python benchmarks/bench_long.py                      # 1 h and 72 h, the ship (below)
    python benchmarks/bench_long.py --hours 1 24 --params FILE [FILE ...] --set ...

Without ``--params`` the scenario is issue 12's: the ship of ``config/marine.yaml`` (15 kn,
moderate sea, a course change every 6 h, the dual-axis 16-position indexing table with
trapezoidal moves, ``nav.vertical_channel: fixed``) with the navigation-grade IMU of
``config/presets/fog_navigation_grade.yaml`` (noise on), IMU at 200 Hz, one output row a
second (``--set`` replaces that last override).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(params: list[str], hours: float, sets: list[str], out: Path) -> dict:
    """One ``rins sim`` of ``hours``; wall time, peak RSS [MB], output rows."""
    cmd = [sys.executable, "-m", "rins_nav.cli", "sim", "--params", *params, "--duration",
           str(hours * 3600.0), "--out", str(out), "--no-progress"]
    for s in sets:
        cmd += ["--set", s]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    before = ru0.ru_maxrss
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"rins sim failed: {proc.stderr.strip()}")
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    peak = ru1.ru_maxrss
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    summary = json.loads((out / "summary.json").read_text())
    return {"hours": hours, "wall_s": wall, "cpu_s": cpu,
            "peak_rss_mb": max(peak, before) / 1024.0,
            "rows": summary["samples"]["output_rows"], "samples": summary["samples"]["imu"],
            "csv_mb": (out / "errors.csv").stat().st_size / 1e6,
            "final_pos_m": sum(x * x for x in summary["final"]["position_error_m"]) ** 0.5}


def main(argv: list[str] | None = None) -> int:
    """Run the durations and print the table; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--params", nargs="+", default=[
        str(ROOT / "config" / "marine.yaml"),
        str(ROOT / "config" / "presets" / "fog_navigation_grade.yaml")])
    parser.add_argument("--hours", type=float, nargs="+", default=[1.0, 72.0])
    parser.add_argument("--set", action="append", default=None, dest="sets")
    args = parser.parse_args(argv)
    sets = args.sets if args.sets is not None else ["nav.output_rate_hz=1.0"]
    print(f"rins sim --params {' '.join(Path(p).name for p in args.params)} "
          f"{' '.join('--set ' + x for x in sets)}", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for h in args.hours:
            # peak RSS of RUSAGE_CHILDREN is the largest child so far: run the short ones
            # first (the default order), so each figure is its own run's
            rows.append(run(args.params, h, sets, Path(tmp) / f"h{h:g}"))
            r = rows[-1]
            print(f"{h:6g} h: {r['samples']:>11,} samples, {r['rows']:>9,} rows, "
                  f"{r['wall_s']:7.1f} s ({r['wall_s'] / h:5.2f} s per simulated hour; "
                  f"CPU {r['cpu_s']:.1f} s), "
                  f"peak RSS {r['peak_rss_mb']:6.0f} MB, errors.csv {r['csv_mb']:.1f} MB, "
                  f"final position error {r['final_pos_m']:.3e} m", flush=True)
    if len(rows) > 1:
        a, b = rows[0], rows[-1]
        print(f"{b['hours'] / a['hours']:g} x the duration: {b['wall_s'] / a['wall_s']:.2f} x "
              f"the time, {b['peak_rss_mb'] / a['peak_rss_mb']:.2f} x the peak memory")
    return 0


if __name__ == "__main__":
    sys.exit(main())
