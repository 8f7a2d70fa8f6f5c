"""``rins campaign``: Monte Carlo runs of an IMU population, a grid of schemes, on Dask.

::

    rins campaign --params FILE [--params FILE ...] --runs N [--set SECTION.NAME=VALUE ...]
                  [--vary SECTION.NAME=V1,V2,...] [--scheduler tcp://HOST:PORT]
                  [--workers K] [--resume] --out DIR

writes ``DIR/campaign.zarr`` (:mod:`rins_nav.campaign.store`), ``DIR/campaign.json``, the
fan charts and CEP curves and ``DIR/index.html`` (:mod:`rins_nav.campaign.pages`).
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav import interrupt
from rins_nav.campaign import engine, store
from rins_nav.campaign.plan import CHANNELS, CampaignPlan, make_plan
from rins_nav.report.plotter import import_in_background
from rins_nav.verbs import paths, scenario_args
from rins_nav.verbs.progress import Progress
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import Scenario, load_scenario, scenario_to_yaml


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``rins campaign``."""
    parser.add_argument("--params", required=True, action="append", metavar="FILE",
                        help="scenario file (ROS 2 parameter-file YAML); repeat to stack a "
                             "preset on a scenario")
    parser.add_argument("--runs", required=True, type=int, metavar="N",
                        help="runs (units and noise realizations) per grid cell")
    scenario_args.add_scenario_arguments(parser, "imu.seed=7")
    parser.add_argument("--vary", action="append", default=[],
                        metavar="SECTION.NAME=V1,V2,...",
                        help="grid axis, e.g. turntable.scheme=none,continuous,reversing; "
                             "repeatable (cartesian product)")
    parser.add_argument("--no-cins", action="store_true",
                        help="do not add the CINS reference cell")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run on this Dask scheduler instead of a local cluster")
    parser.add_argument("--workers", type=int, default=2, metavar="K",
                        help="worker processes of the local cluster (default 2; 0 = in this "
                             "process, no Dask)")
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted campaign in DIR: compute only the "
                             "missing runs")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--no-progress", action="store_true",
                        help="do not show the progress bar")


PAGES_MODULE = "rins_nav.campaign.pages"
"""The figures and pages (matplotlib: about 1.4 s to import), imported while the runs go."""


def _compute(args: argparse.Namespace, plan: CampaignPlan, base: Scenario, path: Path,
             started: engine.EngineStart | None) -> tuple[dict[str, Any], list[int]]:
    """Create the store (unless resuming) and compute the missing runs.

    Returns the engine's result and the runs computed. An interrupted campaign with nothing
    done leaves no store.
    """
    bar = Progress("rins campaign", enabled=not args.no_progress, unit="runs")

    def progress(done: int, total: int, what: str) -> None:
        interrupt.check()
        bar.update(done, total, what)

    created = False
    try:
        if not args.resume:
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f"--out {path.parent}: cannot create: {exc.strerror}"
                                  ) from None
            store.create(path, plan, scenario_to_yaml(base, "base scenario of the campaign"))
            created = True
        todo = np.nonzero(~store.done_runs(path))[0].tolist()
        import_in_background(PAGES_MODULE)
        result = engine.execute(plan, path, todo, workers=args.workers,
                                scheduler=args.scheduler, progress=progress, started=started)
        interrupt.check()
    except BaseException:
        bar.close()
        if not args.resume and (not created or not store.done_runs(path).any()):
            shutil.rmtree(path, ignore_errors=True)  # nothing worth resuming
        raise
    bar.close()
    return result, todo


MAX_STORE_CHUNKS = 4_000_000
"""Most chunks (one file each: a run of a cell) a campaign store may have: a campaign of
10**9 runs grew to 8 GB in 25 s building its store's graph before anything ran."""


def check_store_fits(plan: CampaignPlan, out: Path) -> None:
    """Refuse a campaign whose store cannot be made: too many chunks or bytes for the disk.

    Raises
    ------
    ConfigError
        Naming ``--runs``, with the estimate.
    """
    cells, runs, rows = len(plan.cells), plan.runs, plan.t_rel_s.shape[0]
    chunks = cells * runs + runs
    size = cells * runs * rows * len(CHANNELS) * 8
    free = shutil.disk_usage(out).free
    most = min(MAX_STORE_CHUNKS // (cells + 1),
               max(1, free // max(1, cells * rows * len(CHANNELS) * 8)))
    if chunks > MAX_STORE_CHUNKS or size > free:
        raise ConfigError(
            f"--runs {runs}: the store would hold {chunks:,} chunks, up to "
            f"{size / 1e9:,.1f} GB ({cells} cells x {rows} rows x {len(CHANNELS)} channels a "
            f"run), against at most {MAX_STORE_CHUNKS:,} chunks and {free / 1e9:,.1f} GB free "
            f"under --out {out}; at most {most:,} runs fit")


def run(args: argparse.Namespace) -> int:
    """Run ``rins campaign``; returns 0.

    Raises
    ------
    ConfigError
        For a bad scenario, ``--vary``, ``--runs``, ``--workers``, ``--scheduler``, or an
        output directory that holds another campaign.
    """
    t_start = time.perf_counter()
    overrides = scenario_args.scenario_overrides(args)
    if args.workers < 0:
        raise ConfigError(f"--workers: expected 0 or more, got {args.workers}")
    if args.scheduler is not None:
        engine.check_scheduler(args.scheduler)
    base = load_scenario(args.params, overrides)
    scenario_args.warn(base, "rins campaign")  # every run alike when no error is set
    plan = make_plan(base, args.runs, args.vary, params=tuple(args.params),
                     overrides=tuple(overrides), cins_reference=not args.no_cins)
    out = paths.output_dir(args.out, "--out")  # held: two campaigns cannot share it
    check_store_fits(plan, out)
    path = out / store.STORE_NAME
    if args.resume:
        if not path.exists():
            raise ConfigError(f"--resume: {path} does not exist; run without --resume first")
        try:
            old = store.settings_of(path)
            damaged = store.damaged_runs(path)
        except (store.DamagedStore, Exception) as exc:  # noqa: BLE001
            raise ConfigError(f"--resume: the store is damaged: {exc}; it cannot be "
                              f"resumed (remove {path} or choose another --out)") from None
        if old != plan.settings():
            diff = sorted(k for k in set(old) | set(plan.settings())
                          if old.get(k) != plan.settings().get(k))
            raise ConfigError(f"--resume: {path} holds another campaign (differs in "
                              f"{', '.join(diff)}); use the same options or another --out")
        if damaged:
            runs = sorted(damaged)
            shown = "; ".join(f"run {r}: {damaged[r]}" for r in runs[:3])
            more = f"; and {len(runs) - 3} more" if len(runs) > 3 else ""
            print(f"rins campaign: --resume: {len(runs)} run{'s' if len(runs) > 1 else ''} "
                  f"computed again, their stored errors damaged ({shown}{more})",
                  file=sys.stderr, flush=True)
            store.mark_not_done(path, runs)
    elif path.exists():
        raise ConfigError(f"--out {out}: already holds {store.STORE_NAME}; add --resume "
                          "to finish it or choose another directory")
    with interrupt.stop_on_signals():  # SIGTERM stops as Ctrl-C does, cleanly
        # the engine starts (cluster, workers' imports and kernels) while the store is made
        started = (engine.EngineStart(args.workers, args.scheduler, plan.cells)
                   if args.scheduler is not None or args.workers > 0 else None)
        try:
            result, todo = _compute(args, plan, base, path, started)
            if started is not None:
                started.start_close()  # the cluster stops while the figures are drawn
            pages = importlib.import_module(PAGES_MODULE)
            summary = pages.write_outputs(out, plan, result, computed=len(todo),
                                          wall_s=time.perf_counter() - t_start)
            interrupt.check()
        finally:
            if started is not None:
                started.close()  # still under the handlers: a TERM now stops cleanly too
    print(pages.final_table_text(summary))
    print(f"rins campaign: {plan.runs} runs x {len(plan.cells)} cells "
          f"({len(todo)} computed, {result['engine']}, {result['workers']} workers) in "
          f"{summary['timing_s']['wall']:.1f} s; wrote {out / 'index.html'}")
    return 0
