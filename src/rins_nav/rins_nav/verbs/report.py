"""``rins report``: the options of the report, turned into one call of the library.

The call is :func:`rins_nav.report.make.make_report`; what it writes is listed in
:mod:`rins_nav.report.make`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rins_nav.report import cases, long
from rins_nav.report.make import make_report
from rins_nav.verbs import paths
from rins_nav.verbs.progress import Progress
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import check_value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins report``."""
    parser.add_argument("--out", type=paths.path_arg, default=Path("runs/report"),
                        metavar="DIR", help="output directory (default: runs/report)")
    parser.add_argument("--quick", action="store_true",
                        help="60 s runs and a coarse sweep (under a minute; for tests)")
    parser.add_argument("--config", type=paths.path_arg, default=None, metavar="DIR",
                        help="the config directory holding paper/, default.yaml and presets/ "
                        "(default: the source tree's config/)")
    parser.add_argument("--latitude", type=float, default=35.7, metavar="DEG",
                        help="latitude of the Earth-rotation-on runs (default 35.7)")
    parser.add_argument("--no-progress", action="store_true",
                        help="do not draw the progress bar on stderr")
    parser.add_argument("--long", action="store_true",
                        help="add the long-endurance section (a ship, two presets, five "
                        "schemes; minutes)")
    parser.add_argument("--long-hours", type=float, default=long.DEFAULT_HOURS, metavar="H",
                        help=f"length of the long-endurance runs (default {long.DEFAULT_HOURS:g})")


def run(args: argparse.Namespace) -> int:
    """Make the report; exit status 0.

    ``--latitude`` is checked with the table's rule for ``shared.latitude_deg``, ``--out``
    (created, must take a file) and the memory the runs need
    (:func:`rins_nav.report.make.check_memory`) before any run.

    Raises
    ------
    ConfigError
        For a bad option, a missing config directory or runs that would not fit in memory.
    """
    check_value("shared.latitude_deg", float(args.latitude), f"--latitude {args.latitude:g}")
    config = args.config if args.config is not None else cases.repo_root() / "config"
    hours = float(args.long_hours)
    if args.long and not (0.0 < hours <= 1000.0):
        raise ConfigError(f"--long-hours: {hours!r} is out of range; allowed (0, 1000] h")
    out = paths.output_dir(args.out, "--out")
    shown = not getattr(args, "no_progress", False)
    bar = Progress("rins report", show_after_s=0.0, enabled=shown)
    try:
        summary = make_report(out, quick=bool(args.quick), config_dir=Path(config),
                              latitude_deg=float(args.latitude), progress=bar.update,
                              long_hours=hours if args.long else None)
    finally:
        bar.close()
    if shown:
        print(f"rins report: {summary['runs']} runs in {summary['runs_wall_s']:.1f} s, total "
              f"{summary['wall_s']:.1f} s", file=sys.stderr)
    print(f"rins report: wrote {summary['index']} ({summary['wall_s']:.1f} s)")
    return 0
