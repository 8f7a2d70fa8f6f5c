"""Benchmark of rins campaign: N runs of 600 s at 200 Hz (RINS, the MEMS population, noise).

Prints, for the campaign scenario (config/campaign/mems.yaml with the ADIS16465-1
population preset; one RINS cell, no CINS reference, continuous rotation):

* one ``rins sim`` of the same scenario (``run_offline`` with the open-loop view) and one
  campaign run (``run_offline(open_loop=False)``), best of three, in this process;
* ``rins campaign`` end to end (``rins campaign`` as a subprocess: start-up, local cluster,
  runs, statistics, figures) with 1 and with 2 worker processes, the runs per second and the
  speed-up from 1 to 2 workers;
* with ``--pyins``, the same CINS scenario generated and integrated serially with pyins
  (PyPI ``python-ins``), when it is installed, against one rins CINS run and against the
  same CINS campaign (``rins campaign`` with 2 workers, end to end).

Run from the repository root inside ``. tools/env.sh``::

    python benchmarks/bench_campaign.py --runs 1000
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FILES = ["--params", str(REPO / "config/campaign/mems.yaml"),
         "--params", str(REPO / "config/presets/adis16465_1_population.yaml")]


CINS_SETS = ("nav.mode=cins", "turntable.scheme=none")
"""The CINS campaign timed against pyins: the same scenario with the IMU fixed."""


def _campaign(runs: int, workers: int, duration: float, out: Path,
              sets: tuple[str, ...] = ()) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "rins_nav.cli", "campaign", *FILES, "--runs", str(runs),
           "--duration", repr(duration), "--no-cins", "--workers", str(workers),
           "--no-progress", "--out", str(out)]
    for item in sets:
        cmd += ["--set", item]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, json.loads((out / "campaign.json").read_text())


def _pyins_cins(duration: float, rate_hz: float, runs: int) -> float | None:
    """Seconds per CINS run generated (with errors) and integrated by pyins, or None.

    The same stationary, level IMU at 35.7 N as the campaign; gyro and accelerometer bias,
    white noise and bias walk of the preset's magnitudes; each run seeded by its index.
    """
    try:
        import numpy as np
        from pyins import inertial_sensor, sim, strapdown
    except ImportError:
        return None
    dt = 1.0 / rate_hz
    n = int(duration * rate_hz) + 1
    t = np.arange(n) * dt
    lla = np.zeros((n, 3))
    lla[:, 0], lla[:, 1] = 35.7, 51.4
    rph = np.zeros((n, 3))
    ts = []
    for i in range(runs):
        t0 = time.perf_counter()
        traj, imu = sim.generate_imu(t, lla, rph, sensor_type="increment")
        rng = np.random.RandomState(i)
        g = inertial_sensor.Parameters(bias=rng.normal(0.0, 7.3e-5, 3), noise=4.4e-5,
                                       bias_walk=1.6e-7, rng=rng)
        a = inertial_sensor.Parameters(bias=rng.normal(0.0, 0.015, 3), noise=3.3e-4,
                                       bias_walk=1.7e-6, rng=rng)
        imu = inertial_sensor.apply_imu_parameters(imu, "increment", g, a)
        inc = strapdown.compute_increments_from_imu(imu, "increment")
        integ = strapdown.Integrator(traj.iloc[0])
        integ.integrate(inc)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures; returns 0."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1000, help="runs of the campaign")
    p.add_argument("--duration", type=float, default=600.0, help="simulated seconds per run")
    p.add_argument("--pyins", action="store_true", help="also time pyins (if installed)")
    p.add_argument("--pyins-runs", type=int, default=5,
                   help="pyins runs timed (the median is scaled to --runs)")
    p.add_argument("--skip-campaign", action="store_true",
                   help="only the per-run figures (and pyins), no rins campaign")
    args = p.parse_args(argv)

    from rins_nav.campaign.plan import make_plan
    from rins_nav.core.offline import run_offline
    from rins_sim.world.scenario import load_scenario

    sc = load_scenario([FILES[1], FILES[3]], [f"shared.duration_s={args.duration!r}"])
    plan = make_plan(sc, 1, cins_reference=False)
    cell = plan.cells[0]
    run_offline(cell.run_scenario(0), open_loop=False)  # numba kernels loaded
    best = {}
    for label, ol in (("rins sim (with the open-loop view)", True),
                      ("campaign run (open_loop=False)", False)):
        ts = []
        for i in range(3):
            t0 = time.perf_counter()
            run_offline(cell.run_scenario(i), open_loop=ol)
            ts.append(time.perf_counter() - t0)
        best[label] = min(ts)
        print(f"{label}: {min(ts):.3f} s per run ({sc.n_imu_samples} samples)")
    ratio = best['campaign run (open_loop=False)'] / best['rins sim (with the open-loop view)']
    print(f"campaign run / rins sim: {ratio:.2f}")
    walls = {}
    with tempfile.TemporaryDirectory(prefix="rins-bench-") as tmp:
        for workers in () if args.skip_campaign else (1, 2):
            wall, summ = _campaign(args.runs, workers, args.duration, Path(tmp) / f"w{workers}")
            walls[workers] = wall
            tm = summ["timing_s"]
            print(f"rins campaign, {args.runs} runs x {args.duration:g} s, {workers} worker(s): "
                  f"{wall:.1f} s end to end (runs {tm['runs']:.1f} s, "
                  f"{args.runs / tm['runs']:.2f} runs/s, statistics {tm['statistics']:.1f} s, "
                  f"{tm['per_run_cell_compute']:.3f} s compute per run)")
    if walls:
        print(f"speed-up 1 -> 2 workers (end to end): {walls[1] / walls[2]:.2f}")
    if args.pyins:
        tp = _pyins_cins(args.duration, 200.0, args.pyins_runs)
        if tp is None:
            print("pyins: not installed (pip install python-ins), skipped")
        else:
            cins = load_scenario([FILES[1], FILES[3]],
                                 [f"shared.duration_s={args.duration!r}",
                                  "turntable.scheme=none", "nav.mode=cins"])
            c = make_plan(cins, 1, cins_reference=False).cells[0]
            ts = []
            for i in range(3):
                t0 = time.perf_counter()
                run_offline(c.run_scenario(i), open_loop=False)
                ts.append(time.perf_counter() - t0)
            print(f"pyins, one CINS run generated and integrated serially: {tp:.3f} s "
                  f"(median of {args.pyins_runs}); rins, the same CINS run in this process: "
                  f"{min(ts):.3f} s; ratio {tp / min(ts):.1f}x per run serially")
            if not args.skip_campaign:
                with tempfile.TemporaryDirectory(prefix="rins-bench-") as tmp:
                    wall, _ = _campaign(args.runs, 2, args.duration, Path(tmp) / "cins",
                                        CINS_SETS)
                print(f"{args.runs} CINS runs with pyins serially (projected from the "
                      f"median): {tp * args.runs:.0f} s; the same CINS campaign with rins "
                      f"(2 workers, end to end): {wall:.1f} s; ratio {tp * args.runs / wall:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
