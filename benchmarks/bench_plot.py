"""What ``errors.png`` costs a ``rins sim``: the same run with and without its figure.

Each case runs as fresh ``rins sim`` processes, alternately with ``--no-plot`` and without
(so a change of the machine's load hits both alike), ``--repeat`` times each; printed side
by side: the median wall and CPU time of the whole process, their difference (what the
figure costs end to end: the background import of matplotlib and the drawing), and the
drawing's own time as ``rins sim`` reports it::

    . tools/env.sh
    python benchmarks/bench_plot.py                 # the 1 h ship of bench_long.py, default
    python benchmarks/bench_plot.py --case default --repeat 5

Cases: ``ship1h`` (``config/marine.yaml`` with the navigation-grade FOG preset, 1 h at
200 Hz, a row a second: the 1 h run of ``bench_long.py``), ``default``
(``config/default.yaml``, 600 s, with ``--compare-cins``: the README's figure).
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "ship1h": (["config/marine.yaml", "config/presets/fog_navigation_grade.yaml"],
               ["--duration", "3600", "--set", "nav.output_rate_hz=1.0"]),
    "default": (["config/default.yaml"], ["--compare-cins"]),
}


def one(params: list[str], extra: list[str], plot: bool, out: Path) -> dict[str, float]:
    """One ``rins sim`` process: wall [s], CPU [s], drawing [s] (0 without the figure)."""
    cmd = [sys.executable, "-m", "rins_nav.cli", "sim", "--params", *params, *extra,
           "--out", str(out), "--no-progress"] + ([] if plot else ["--no-plot"])
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"rins sim failed: {proc.stderr.strip()}")
    drawn = 0.0
    m = re.search(r"errors\.png in ([0-9.]+) s", proc.stdout)
    if plot:
        if m is None or not (out / "errors.png").is_file():
            raise SystemExit(f"no errors.png reported: {proc.stdout}")
        drawn = float(m.group(1))
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    return {"wall": wall, "cpu": cpu, "drawn": drawn}


def main(argv: list[str] | None = None) -> int:
    """Run the cases; print the table; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=sorted(CASES), action="append")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.case or ["ship1h"]:
            params, extra = CASES[case]
            runs: dict[bool, list[dict[str, float]]] = {False: [], True: []}
            for i in range(args.repeat):
                for plot in (False, True):
                    runs[plot].append(one(params, extra, plot, Path(tmp) / f"{case}{i}{plot}"))
            med = {p: {k: statistics.median(r[k] for r in rs) for k in ("wall", "cpu", "drawn")}
                   for p, rs in runs.items()}
            a, b = med[False], med[True]
            print(f"{case}: median of {args.repeat}, wall without / with the figure "
                  f"{a['wall']:.2f} / {b['wall']:.2f} s (+{b['wall'] - a['wall']:.2f} s, "
                  f"{100 * (b['wall'] - a['wall']) / a['wall']:+.0f} %), CPU {a['cpu']:.2f} / "
                  f"{b['cpu']:.2f} s (+{b['cpu'] - a['cpu']:.2f} s); drawing as reported "
                  f"{b['drawn']:.2f} s ({100 * b['drawn'] / a['wall']:.0f} % of the run "
                  "without it)")
            print("  walls without: " + " ".join(f"{r['wall']:.2f}" for r in runs[False])
                  + "; with: " + " ".join(f"{r['wall']:.2f}" for r in runs[True])
                  + "; drawing: " + " ".join(f"{r['drawn']:.2f}" for r in runs[True]))
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
