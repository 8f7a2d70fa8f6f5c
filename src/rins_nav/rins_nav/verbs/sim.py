"""``rins sim``: run a scenario through the core offline (no DDS) and write its errors.

::

    rins sim --params FILE [FILE ...] [--set section.name=value ...] [--duration S]
             [--open-loop] --out DIR

writes ``DIR/summary.json`` and ``DIR/errors.csv``; the computation is
:func:`rins_nav.core.offline.run_offline`. The paper's open-loop view (``open_loop`` in the
summary) is computed for a paper case or with ``--open-loop``
(:func:`rins_nav.core.offline.wants_open_loop`); elsewhere the summary has ``null`` there.
"""

from __future__ import annotations

import argparse

import numpy as np

from rins_nav.core.offline import (
    ERRORS_FILE,
    FILTER_FILE,
    ErrorsCsv,
    FilterCsv,
    check_offline,
    run_offline,
    wants_open_loop,
)
from rins_nav.verbs import paths, scenario_args
from rins_nav.verbs.progress import Progress
from rins_sim.world.scenario import load_scenario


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
    parser.add_argument("--no-progress", action="store_true",
                        help="do not show the progress bar")


def run(args: argparse.Namespace) -> int:
    """Run ``rins sim``; returns 0.

    The scenario and ``--out`` are checked before the simulation: the directory is created
    and must take a file.

    Raises
    ------
    ConfigError
        For an invalid scenario, override, duration or output directory.
    """
    labelled = scenario_args.labelled_overrides(args)
    overrides = [item for item, _ in labelled]
    scenario = load_scenario(args.params, labelled)
    check_offline(scenario)  # before any file or warning (run_offline checks it again)
    out = paths.output_dir(args.out, "--out")
    scenario_args.warn(scenario, "rins sim")
    # rows go to errors.csv as they are computed: memory does not grow with the duration
    csv = ErrorsCsv(out / ERRORS_FILE)
    fcsv = (FilterCsv(out / FILTER_FILE, scenario.nav.filter_states)
            if scenario.nav.filter != "none" else None)
    bar = Progress("rins sim", enabled=not args.no_progress)
    try:
        result = run_offline(scenario, scenario_path=" ".join(map(str, args.params)),
                             overrides=tuple(overrides), progress=bar.update,
                             open_loop=wants_open_loop(scenario, args.open_loop),
                             keep_rows=False, on_rows=csv.write,
                             on_filter=None if fcsv is None else fcsv.write)
    finally:
        bar.close()
        csv.close()
        if fcsv is not None:
            fcsv.close()
    p_sum, p_csv = result.write(out)
    fe = result.final
    print(f"rins sim: {result.mode}, {result.n_imu} IMU samples, "
          f"{result.scenario.world.duration_s:g} s; final attitude error "
          f"{np.linalg.norm(fe.attitude_rad[-1]):.3e} rad, position error "
          f"{np.linalg.norm(fe.position_m[-1]):.3e} m")
    if fcsv is not None:
        print(f"wrote {p_sum}, {p_csv} and {fcsv.path}")
    else:
        print(f"wrote {p_sum} and {p_csv}")
    return 0
