"""``rins sim``: run a scenario through the core offline (no DDS) and write its errors.

::

    rins sim --params FILE [FILE ...] [--set section.name=value ...] [--duration S]
             [--open-loop] [--compare-cins] [--no-plot] --out DIR

writes ``DIR/summary.json``, ``DIR/errors.csv`` and their picture ``DIR/errors.png``
(:mod:`rins_nav.report.run_plots`); the computation is
:func:`rins_nav.core.offline.run_offline`. The paper's open-loop view (``open_loop`` in the
summary) is computed for a paper case or with ``--open-loop``
(:func:`rins_nav.core.offline.wants_open_loop`); elsewhere the summary has ``null`` there.
``--compare-cins`` also runs the scenario's CINS counterpart (the IMU fixed to the body,
``nav.mode: cins``) through the same navigator into ``DIR/cins/``, drawn on the same axes.

The figure's helper process (:class:`rins_nav.report.plotter.Plotter`) forks as the verb
starts, before the modules that load numba are imported (in the functions below): it imports
matplotlib on the core this process's start-up leaves idle.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rins_nav.report import run_plots, run_rows
from rins_nav.report.plotter import Plotter
from rins_nav.verbs import paths, scenario_args
from rins_nav.verbs.progress import Progress
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import Scenario, load_scenario

if TYPE_CHECKING:
    from rins_nav.core.offline import OfflineResult


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``rins sim``."""
    parser.add_argument("--params", required=True, metavar="FILE", type=paths.path_arg,
                        nargs="+",
                        help="scenario file (ROS 2 parameter-file YAML); several are merged "
                             "in order (e.g. a scenario, then an IMU preset)")
    scenario_args.add_scenario_arguments(parser, "turntable.rate_dps=36.0")
    parser.add_argument("--out", required=True, metavar="DIR", type=paths.path_arg,
                        help="output directory for summary.json and errors.csv")
    parser.add_argument("--open-loop", action="store_true",
                        help="also compute the paper's open-loop view (computed by default "
                             "only for a paper case: stationary, IMU fixed or turning about "
                             "one axis)")
    parser.add_argument("--compare-cins", action="store_true",
                        help="also run the scenario's CINS counterpart (IMU fixed to the body, "
                             "nav.mode cins) through the same navigator into DIR/cins/, "
                             "drawn beside it in errors.png")
    parser.add_argument("--no-plot", action="store_true",
                        help="do not draw errors.png")
    parser.add_argument("--no-progress", action="store_true",
                        help="do not show the progress bar")


def cins_counterpart(scenario: Scenario) -> Scenario:
    """The scenario with the IMU fixed to the body and a CINS navigation (``--compare-cins``).

    Raises
    ------
    ConfigError
        When the scenario is a CINS already.
    """
    from rins_nav.campaign.plan import CINS_OVERRIDES
    from rins_nav.core.offline import check_offline

    if scenario.nav.mode == "cins":
        raise ConfigError("--compare-cins: the scenario is a CINS already (nav.mode: cins); "
                          "it compares a RINS with its CINS counterpart")
    sc = scenario.with_overrides(list(CINS_OVERRIDES))
    check_offline(sc)
    return sc


def _tee(*fns: Callable[[Any], None] | None) -> Callable[[Any], None] | None:
    """One callback calling every given one (None when none is given)."""
    live = [f for f in fns if f is not None]
    if not live:
        return None
    if len(live) == 1:
        return live[0]

    def call(x: Any) -> None:
        for f in live:
            f(x)

    return call


def simulate(scenario: Scenario, out: Path, args: argparse.Namespace, overrides: list[str],
             rows: run_rows.RunRows | None) -> tuple[OfflineResult, list[Path]]:
    """One scenario through :func:`run_offline` into ``out``; the files written."""
    from rins_nav.core.offline import (
        ERRORS_FILE,
        FILTER_FILE,
        ErrorsCsv,
        FilterCsv,
        run_offline,
        wants_open_loop,
    )

    # rows go to errors.csv as they are computed: memory does not grow with the duration
    csv = ErrorsCsv(out / ERRORS_FILE)
    fcsv = (FilterCsv(out / FILTER_FILE, scenario.nav.filter_states)
            if scenario.nav.filter != "none" else None)
    bar = Progress("rins sim", enabled=not args.no_progress)
    try:
        result = run_offline(scenario, scenario_path=" ".join(map(str, args.params)),
                             overrides=tuple(overrides), progress=bar.update,
                             open_loop=wants_open_loop(scenario, args.open_loop),
                             keep_rows=False,
                             on_rows=_tee(csv.write, rows and rows.on_rows),
                             on_filter=_tee(fcsv and fcsv.write, rows and rows.on_filter),
                             on_open_loop=rows and rows.on_open_loop)
    finally:
        bar.close()
        csv.close()
        if fcsv is not None:
            fcsv.close()
    p_sum, p_csv = result.write(out)
    return result, [p_sum, p_csv] + ([fcsv.path] if fcsv is not None else [])


def run(args: argparse.Namespace) -> int:
    """Run ``rins sim``; returns 0.

    The scenario and ``--out`` are checked before the simulation: the directory is created
    and must take a file.

    Raises
    ------
    ConfigError
        For an invalid scenario, override, duration or output directory.
    """
    t_start = time.perf_counter()
    # the figure's helper forks first: it imports matplotlib while this process imports numba
    plotter = None if args.no_plot else Plotter()
    try:
        return _run(args, plotter, t_start)
    finally:
        if plotter is not None:
            plotter.close()


def _run(args: argparse.Namespace, plotter: Plotter | None, t_start: float) -> int:
    from rins_nav.core.offline import check_offline, closed_form_rows

    labelled = scenario_args.labelled_overrides(args)
    overrides = [item for item, _ in labelled]
    scenario = load_scenario(args.params, labelled)
    check_offline(scenario)  # before any file or warning (run_offline checks it again)
    cins = cins_counterpart(scenario) if args.compare_cins else None
    out = paths.output_dir(args.out, "--out")
    scenario_args.warn(scenario, "rins sim")
    runs = [(scenario, out, scenario.nav.mode.upper())]
    if cins is not None:
        runs.append((cins, paths.output_dir(out / "cins", "--out"), "CINS"))
    stacks = []
    for sc, where, label in runs:
        rows = None if plotter is None else run_rows.RunRows(run_rows.expected_rows(sc))
        result, written = simulate(sc, where, args, overrides, rows)
        fe = result.final
        print(f"rins sim: {label.lower() if where != out else result.mode}, "
              f"{result.n_imu} IMU samples, {result.scenario.world.duration_s:g} s; final "
              f"attitude error {np.linalg.norm(fe.attitude_rad[-1]):.3e} rad, position error "
              f"{np.linalg.norm(fe.position_m[-1]):.3e} m")
        print("wrote " + ", ".join(map(str, written[:-1])) + f" and {written[-1]}")
        if rows is not None:
            stacks.append(rows.stack(label, lambda t, sc=sc: closed_form_rows(sc, t)))
    if plotter is not None and stacks:
        t_run = time.perf_counter() - t_start
        source = " ".join(map(str, args.params)) + "".join(f" --set {o}" for o in overrides)
        drawn = plotter.errors(
            stacks[::-1], out / run_plots.ERRORS_FIGURE,
            title=run_plots.errors_title("rins sim", source),
            subtitle=run_plots.describe(scenario)
            + (" (CINS: the IMU fixed to the body)" if cins is not None else ""))
        print(run_plots.cost_line(drawn, t_run))
    return 0
