"""``rins record``: the options of the recorder, turned into :func:`rins_nav.live.record.record`.

What the recorder does (QoS, draining, bounded loss) is documented in
:mod:`rins_nav.live.record`.
"""

from __future__ import annotations

import argparse
import sys

from rins_nav.bag.writer import scenario_yaml_of
from rins_nav.live.record import default_out_dir, parse_topics, record
from rins_nav.verbs import paths
from rins_sim.errors import ConfigError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins record``."""
    parser.add_argument("--out", "-o", type=paths.path_arg, default=None,
                        help="bag directory to create (default rins_bag_<date>-<time>)")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="topics to record, NAME or NAME:pkg/msg/Type (default: the "
                             "pipeline's topics: imu/data, encoder, joint_states, truth, "
                             "nav/state, nav/error, nav/odometry, nav/fix in the root, /cins "
                             "and /rins namespaces, "
                             "/diagnostics, /clock)")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds (wall clock); default: until SIGINT/SIGTERM")
    parser.add_argument("--idle-timeout", type=float, default=None, metavar="S",
                        help="stop when no message arrived for S seconds (after the first)")
    parser.add_argument("--params", type=paths.path_arg, default=None, metavar="FILE",
                        help="scenario file of the run, stored with the bag")
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.NAME=VALUE",
                        dest="overrides", help="scenario override of the run (repeatable)")
    parser.add_argument("--compress", action=argparse.BooleanOptionalAction, default=True,
                        help="zstd-compress the MCAP chunks, inside the MCAP file, which every "
                             "MCAP reader and rosbag2 read (default: on; about 5 times smaller)")
    parser.add_argument("--nav-first", type=float, default=None, metavar="S",
                        help="subscribe to a stack's world streams (imu/data, encoder, truth) "
                             "only once this recorder is matched with the stack's navigation "
                             "outputs (nav/state, nav/error, nav/odometry, nav/fix), at most "
                             "S seconds after the "
                             "start: for runs whose simulators wait for the recorder (rins run "
                             "--record), so that the first navigation outputs are recorded too")
    parser.add_argument("--ready-file", type=paths.path_arg, default=None, metavar="FILE",
                        help="create FILE once subscribed (for scripts starting publishers)")


def run(args: argparse.Namespace) -> int:
    """Run ``rins record``; return the exit status.

    The paths are checked before subscribing: ``--out`` must be new in a place that takes
    it, the directory of ``--ready-file`` must take a file.

    Raises
    ------
    BagError, ConfigError
    """
    out = paths.new_dir(args.out if args.out is not None else default_out_dir(), "--out")
    if args.ready_file is not None:
        paths.output_dir(args.ready_file.parent, "--ready-file", exclusive=False)
    topics = parse_topics(args.topics)
    scenario_yaml = None
    if args.params is not None or args.overrides:
        scenario_yaml = scenario_yaml_of(args.params, args.overrides)

    def ready() -> None:
        # started by rins run: stop (drain, close the bag) when it ends, however it ends
        from rins_sim.ros.node import watch_parent

        watch_parent()
        print(f"rins record: recording {len(topics)} topics to {out} "
              "(Ctrl-C or SIGTERM stops)", file=sys.stderr, flush=True)
        if args.ready_file is not None:
            args.ready_file.write_text(f"{out}\n", encoding="utf-8")

    if args.nav_first is not None and not args.nav_first > 0.0:
        raise ConfigError(f"--nav-first: expected a positive number of seconds, got "
                          f"{args.nav_first!r}")
    result = record(out, topics, duration_s=args.duration, idle_timeout_s=args.idle_timeout,
                    scenario_yaml=scenario_yaml, compress=args.compress,
                    nav_first_s=args.nav_first, on_ready=ready)
    per_topic = ", ".join(f"{t} {n}" for t, n in result.counts.items() if n)
    print(f"rins record: {result.total} messages written to {result.path} "
          f"(stopped by {result.stopped_by}){': ' + per_topic if per_topic else ''}",
          file=sys.stderr, flush=True)
    return 0
