"""What ``rins sim`` holds before its first output row, and how soon SIGINT stops it.

Starts ``rins sim --no-plot`` (the real command, a process of its own) for each duration and
IMU rate asked, waits until ``errors.csv`` holds its first row, and prints the process's
peak resident set at that moment (``VmHWM`` of ``/proc/<pid>/status``), the wall time to
that row, then sends SIGINT and prints how long the process took to end and its status.

With ``--old REV`` the same runs are made side by side with the source of git revision
``REV`` (``git archive`` into a temporary folder, put first on ``PYTHONPATH``; a first
short run compiles its numba kernels), so that the ratio is taken under the same load::

    . tools/env.sh
    python benchmarks/bench_first_row.py                           # this tree
    python benchmarks/bench_first_row.py --old main~3 --durations 1e5 1e6

The memory figures do not depend on the machine's load; the times do (``uptime`` is
printed).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HANG_GUARD_S = 600.0
"""Longest wait for a first row or an end (a hang, not a figure)."""


def _peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")  # pragma: no cover - every Linux process has it


def _has_row(path: Path) -> bool:
    try:
        with path.open("rb") as f:
            return f.read(1 << 16).count(b"\n") >= 2  # the header and a row
    except FileNotFoundError:
        return False


def one_run(duration_s: float, rate_hz: float, out: Path, src: Path | None) -> dict:
    """One ``rins sim``: peak RSS at its first row [MiB], times [s], exit status."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(src / "rins_nav"), str(src / "rins_sim"), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, "-c", "import sys; from rins_nav.cli import main; "
           "sys.exit(main(sys.argv[1:]))", "sim", "--params", str(REPO / "config/default.yaml"),
           "--no-plot", "--no-progress", "--out", str(out), "--duration", f"{duration_s:g}",
           "--set", f"imu.rate_hz={float(rate_hz)!r}"]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         cwd=REPO)
    row = {"duration_s": duration_s, "rate_hz": rate_hz}
    try:
        while not _has_row(out / "errors.csv"):
            if p.poll() is not None:
                row["refused"] = p.stderr.read().decode(errors="replace").strip()[-200:]
                return row
            if time.perf_counter() - t0 > HANG_GUARD_S:
                row["refused"] = "no first row within the hang guard"
                return row
            time.sleep(0.05)
        row["first_row_s"] = time.perf_counter() - t0
        row["peak_rss_mb"] = _peak_rss_mb(p.pid)
        t1 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        row["status"] = p.wait(timeout=HANG_GUARD_S)
        row["stop_s"] = time.perf_counter() - t1
        return row
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stderr.close()


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring); exit status 0."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--durations", type=float, nargs="+", default=[1e3, 1e5, 1e7])
    ap.add_argument("--rates", type=float, nargs="+", default=[200.0, 10000.0])
    ap.add_argument("--old", help="git revision to run side by side (its source)")
    args = ap.parse_args(argv)
    print("load:", os.getloadavg())
    trees: list[tuple[str, Path | None]] = [("this tree", None)]
    with tempfile.TemporaryDirectory(prefix="bench-first-row-") as tmp:
        if args.old:
            old = Path(tmp) / "old"
            old.mkdir()
            archive = subprocess.run(["git", "archive", args.old, "src"], cwd=REPO,
                                     check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(old)], input=archive, check=True)
            trees.append((args.old, old / "src"))
            one_run(10.0, 200.0, Path(tmp) / "warm", old / "src")  # its kernels compile
        print(f"{'tree':>12} {'duration':>9} {'rate':>7} {'first row':>10} {'peak RSS':>10} "
              f"{'SIGINT->end':>11} {'status':>6}")
        for d in args.durations:
            for r in args.rates:
                for name, src in trees:
                    out = Path(tmp) / f"run-{len(os.listdir(tmp))}"
                    row = one_run(d, r, out, src)
                    if "refused" in row:
                        print(f"{name:>12} {d:9.0e} {r:7g}  refused: {row['refused']}")
                        continue
                    print(f"{name:>12} {d:9.0e} {r:7g} {row['first_row_s']:9.1f}s "
                          f"{row['peak_rss_mb']:7.0f} MiB {row['stop_s']:10.1f}s "
                          f"{row['status']:6d}")
    print("load:", os.getloadavg())
    return 0


if __name__ == "__main__":
    sys.exit(main())
