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
    rec = parser.add_argument_group(
        "offline, a recording with the hardware parameters (nav.time_base: stamps; "
        "docs/hardware.md)")
    rec.add_argument("--imu-topic", metavar="TOPIC",
                     help="the sensor_msgs/Imu topic to navigate (default: the bag's only one)")
    rec.add_argument("--encoder-topic", metavar="TOPIC",
                     help="the table's EncoderReading or JointState topic (nav.mode rins; "
                          "default: the only one of nav.encoder_source's type)")
    rec.add_argument("--fix-topic", metavar="TOPIC",
                     help="sensor_msgs/NavSatFix fixes for the filter (nav.fix_source topic; "
                          "default: the only one)")
    rec.add_argument("--reference", metavar="TOPIC",
                     help="a reference solution (nav_msgs/Odometry, geometry_msgs/PoseStamped "
                          "or sensor_msgs/NavSatFix): errors.csv")
    rec.add_argument("--reference-origin", type=paths.origin_arg, metavar="LAT_DEG,LON_DEG,H_M",
                     help="origin of an Odometry/PoseStamped reference's local ENU frame "
                          "(default: nav.initial_latitude_deg, _longitude_deg, _height_m)")
    rec.add_argument("--bag-out", type=paths.path_arg, metavar="DIR2",
                     help="also write the input bag plus nav/state, nav/odometry, nav/fix")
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
    """``rins replay --offline``: the bag navigated, then its picture.

    ``errors.png`` of every stack of a bag of rins runs; ``solution.png`` of a recording
    navigated with the hardware parameters (its ``solution.csv``, and ``errors.csv``
    against a reference when one was given).
    """
    from rins_nav.bag.renav import RecordingOptions, renavigate_bag

    t_start = time.perf_counter()
    if args.params is not None:
        paths.input_file(args.params, "--params")
    paths.output_dir(args.out, "--out")
    bag_out = None
    if args.bag_out is not None:
        paths.new_dir(args.bag_out, "--bag-out")

        def bag_out(bag, scenario):  # noqa: ANN001, ANN202
            from rins_nav.live.bag_out import SolutionBag

            return SolutionBag(args.bag_out, bag, scenario)
    opts = RecordingOptions(imu=args.imu_topic, encoder=args.encoder_topic,
                            fix=args.fix_topic, reference=args.reference,
                            reference_origin=args.reference_origin, bag_out=bag_out)
    results = renavigate_bag(args.bag, args.out, overrides=args.overrides, params=args.params,
                             stacks=args.ns, recording=opts)
    if plotter is None or not results:
        return 0
    out = Path(args.out)
    sets = "".join(f" --set {o}" for o in args.overrides)
    from rins_nav.bag.recording import SOLUTION_FILE, RecordingResult
    from rins_nav.core.offline import ERRORS_FILE

    if set(results) == {""} and isinstance(results[""], RecordingResult):
        sol = run_rows.read_solution_csv(out / SOLUTION_FILE)
        if not sol.t_s.shape[0]:
            print(f"rins replay: no solution row: no {run_plots.SOLUTION_FIGURE}",
                  file=sys.stderr)
            return 0
        errors = None
        if args.reference is not None and (out / ERRORS_FILE).is_file():
            sigma = None if sol.sigma is None else run_rows.keep_rows(sol.t_s, sol.sigma)
            errors = run_rows.StackErrors(
                "reference", run_rows.keep_errors(run_rows.read_errors_csv(out / ERRORS_FILE)),
                sigma=sigma)
        drawn = plotter.solution(
            sol, out / run_plots.SOLUTION_FIGURE,
            title=f"rins replay --offline: {args.bag}{sets}: the navigation solution",
            subtitle=(f"{args.imu_topic or 'the IMU'} navigated with {args.params}"
                      + (f", errors against {args.reference}" if errors is not None else "")),
            errors=errors)
    else:
        stacks = [run_rows.result_stack(r, stack_label(ns, r.mode)) for ns, r in results.items()]
        main = next((r for r in results.values() if r.mode == "rins"),
                    next(iter(results.values())))
        sub = run_plots.describe(main.scenario)
        if len(results) > 1 and any(r.mode == "cins" for r in results.values()):
            sub += " (CINS: the IMU fixed to the body)"
        source = f"{args.bag} " + ", ".join(ns or "/" for ns in results) + sets
        drawn = plotter.errors(stacks, out / run_plots.ERRORS_FIGURE,
                               title=run_plots.errors_title("rins replay --offline", source),
                               subtitle=sub)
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
    for name in ("imu_topic", "encoder_topic", "fix_topic", "reference", "reference_origin",
                 "bag_out"):
        if getattr(args, name) is not None:
            raise ConfigError(f"--{name.replace('_', '-')} is for --offline")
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
