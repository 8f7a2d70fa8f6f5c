"""``rins replay BAG``: a recorded bag navigated again, live or offline.

Live is :func:`rins_nav.live.replay.replay_live`, offline
:func:`rins_nav.bag.renav.renavigate_bag`; both are described in :mod:`rins_nav.live.replay`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from rins_nav import interrupt
from rins_nav.bag.reader import open_bag
from rins_nav.live.replay import replay_live
from rins_nav.report import run_plots, run_rows
from rins_nav.report.plotter import Plotter
from rins_nav.verbs import paths
from rins_sim.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins replay``."""
    parser.add_argument("bag", metavar="BAG", type=paths.path_arg, help="bag directory")
    parser.add_argument("--offline", action="store_true",
                        help="navigate straight from the bag (no DDS); needs --out")
    parser.add_argument("--out", type=paths.path_arg, metavar="DIR",
                        help="offline: directory for summary.json and errors.csv")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.NAME=VALUE",
                        dest="overrides",
                        help="offline: override a navigation parameter of the stored "
                             "scenario, e.g. nav.output_rate_hz=50.0 or "
                             "nav.earth_model=wgs84_no_rotation (repeatable)")
    parser.add_argument("--no-plot", action="store_true",
                        help="offline: do not draw errors.png")
    parser.add_argument("--params", type=paths.path_arg, metavar="FILE",
                        help="scenario file to use instead of the one stored in the bag")
    parser.add_argument("--ns", action="append", default=None, metavar="NAMESPACE",
                        help="replay only this stack (/, /cins, /rins; repeatable)")
    parser.add_argument("--rate", type=float, default=1.0, metavar="R",
                        help="live: speed-up of the recorded timing (default 1.0; 0 = as fast "
                             "as the subscribers take the data)")
    parser.add_argument("--no-clock", action="store_true", help="live: do not publish /clock")
    parser.add_argument("--no-param-nodes", action="store_true",
                        help="live: do not serve the scenario as the imu/turntable nodes")
    parser.add_argument("--wait-subscribers", type=int, default=1, metavar="N",
                        help="live: matched subscriptions per topic before publishing "
                             "(default 1)")
    parser.add_argument("--wait-timeout", type=float, default=60.0, metavar="S",
                        help="live: longest wait for them (default 60 s)")


def _offline(args: argparse.Namespace, plotter: Plotter | None) -> int:
    """``rins replay --offline``: every stack re-navigated, then ``errors.png`` of them all."""
    from rins_nav.bag.renav import renavigate_bag

    t_start = time.perf_counter()
    if args.params is not None:
        paths.input_file(args.params, "--params")
    paths.output_dir(args.out, "--out")
    results = renavigate_bag(args.bag, args.out, overrides=args.overrides, params=args.params,
                             stacks=args.ns)
    if plotter is not None and results:
        stacks = [run_rows.result_stack(r, stack_label(ns, r.mode)) for ns, r in results.items()]
        first = next(iter(results.values()))
        source = f"{args.bag} " + ", ".join(ns or "/" for ns in results) + "".join(
            f" --set {o}" for o in args.overrides)
        drawn = plotter.errors(stacks, Path(args.out) / run_plots.ERRORS_FIGURE,
                               title=run_plots.errors_title("rins replay --offline", source),
                               subtitle=run_plots.describe(first.scenario))
        print(f"rins replay: {run_plots.cost_line(drawn, time.perf_counter() - t_start)}",
              file=sys.stderr)
    return 0


def stack_label(namespace: str, mode: str) -> str:
    """A stack's name in the figure: ``CINS`` for /cins, the mode for the root, else its name."""
    name = namespace.strip("/")
    if not name:
        return mode.upper()
    return name.upper() if name in ("cins", "rins") else name


def run(args: argparse.Namespace) -> int:
    """Run ``rins replay``; return the exit status.

    Raises
    ------
    BagError, ConfigError
        For an unreadable bag, a missing stream or an invalid option.
    """
    if args.offline:
        if args.out is None:
            raise ConfigError("--offline needs --out DIR (where summary.json and errors.csv "
                              "go)")
        # the figure's helper forks first: it imports matplotlib while this process reads
        plotter = None if args.no_plot else Plotter()
        try:
            return _offline(args, plotter)
        finally:
            if plotter is not None:
                plotter.close()
    if args.no_plot:
        raise ConfigError("--no-plot is for --offline; a live replay draws nothing")
    if args.out is not None:
        raise ConfigError("--out is for --offline; a live replay publishes, the navigation "
                          "node writes the results")
    if args.overrides:
        raise ConfigError("--set is for --offline; live, start the navigation node with the "
                          "parameters you want (e.g. --ros-args -p output_rate_hz:=50.0)")
    if not args.rate >= 0.0:
        raise ConfigError(f"--rate: expected a number >= 0, got {args.rate!r}")
    if args.params is not None and not args.params.is_file():
        raise ConfigError(f"--params {args.params}: no such file")
    with open_bag(args.bag) as bag, interrupt.stop_on_signals():  # SIGTERM as Ctrl-C
        result = replay_live(bag, rate=args.rate, stacks=args.ns, clock=not args.no_clock,
                             wait_subscribers=args.wait_subscribers,
                             wait_timeout_s=args.wait_timeout, params=args.params,
                             host_params=not args.no_param_nodes)
    total = sum(n for t, n in result.counts.items() if t != "/clock")
    print(f"rins replay: published {total} messages ({result.span_s:.3f} s recorded) in "
          f"{result.wall_s:.3f} s, all acknowledged {result.ack_s:.3f} s later: "
          + ", ".join(f"{t} {n}" for t, n in result.counts.items()),
          file=sys.stderr, flush=True)
    return 0
