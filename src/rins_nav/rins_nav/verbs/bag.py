"""``rins bag COMMAND``: the bag tools (info, recover, export, trajectory, import).

Each command is a pair here: ``_<command>_arguments(parser)`` declares its options and
``_<command>(args) -> int`` calls the library (:mod:`rins_nav.bag`) and prints the result.
A new bag command is one more pair and one more row of :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from rins_nav.bag import import_log
from rins_nav.bag.export import FORMATS, export
from rins_nav.bag.info import describe, format_text
from rins_nav.bag.reader import open_bag
from rins_nav.bag.recover import ORIG_SUFFIX, recover
from rins_nav.bag.trajectory import bag_trajectory
from rins_nav.verbs import paths
from rins_sim.errors import ConfigError

INFO_HELP = "topics, types, counts, time span, stored scenario"
"""One-line help of ``rins bag info``."""


def _info_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins bag info``."""
    parser.description = ("Describe a bag: topics, types, message counts, time span and the "
                          "scenario it was recorded with.")
    parser.add_argument("bag", metavar="BAG", type=paths.path_arg,
                        help="bag directory (holding metadata.yaml)")
    parser.add_argument("--scenario", action="store_true",
                        help="also print the stored scenario file verbatim")
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")


def _info(args: argparse.Namespace) -> int:
    """Run ``rins bag info``; return the exit status.

    Raises
    ------
    BagError
        If the bag cannot be read.
    """
    with open_bag(args.bag, verify_chunks=True) as bag:
        info = describe(bag)
        text = bag.scenario_yaml
    if args.json:
        if args.scenario:
            info["scenario_yaml"] = text
        json.dump(info, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(format_text(info))
    if args.scenario:
        print("--- stored scenario ---" if text else "--- no stored scenario ---")
        if text:
            sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


RECOVER_HELP = "make a valid bag of one whose recorder died (keeps every intact chunk)"
"""One-line help of ``rins bag recover``."""


def _recover_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins bag recover``."""
    parser.description = (
        "Make a valid bag of one whose recorder died (SIGKILL, power loss: an MCAP without "
        "summary or footer, no metadata.yaml). Keeps every complete chunk whose CRC "
        "checks, writes the MCAP again with its summary and indexes and metadata.yaml, and "
        "reports what was kept and what was lost (messages per topic, time spans). Exit "
        "status 0 when something was recovered, 2 when nothing is recoverable or the bag "
        "is complete already.")
    parser.add_argument("bag", metavar="DIR", type=Path,
                        help="bag directory whose recorder died (holding the .mcap file)")
    parser.add_argument("--out", type=Path, default=None, metavar="OUT",
                        help="write the recovered bag to this new directory (default: in "
                             f"place, the damaged file kept as <name>.mcap{ORIG_SUFFIX})")


def _recover(args: argparse.Namespace) -> int:
    """Run ``rins bag recover``; return the exit status.

    Raises
    ------
    BagError
        If nothing is recoverable.
    """
    _, report = recover(args.bag, args.out)
    print(report)
    sys.stdout.flush()
    return 0


EXPORT_HELP = ("every topic as a table (csv or parquet), one column per field, units in the "
               "header")


def _export_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins bag export``."""
    parser.add_argument("bag", type=Path, metavar="BAG", help="bag directory")
    parser.add_argument("--format", choices=FORMATS, default="csv",
                        help="table format (default csv)")
    parser.add_argument("--out", "-o", type=Path, required=True, metavar="DIR",
                        help="directory for the tables, one file per topic at its path")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC",
                        help="only these topics (default: every topic with messages)")


def _export(args: argparse.Namespace) -> int:
    """Run ``rins bag export``; return the exit status."""
    paths.output_dir(args.out, "--out")
    written = export(args.bag, args.out, args.format, args.topics)
    for topic, path in written.items():
        print(f"{topic} -> {path}", file=sys.stdout)
    print(f"rins bag export: {len(written)} topics written to {args.out}", file=sys.stderr)
    return 0


TRAJECTORY_HELP = ("a pose topic (Odometry or PoseStamped) as a trajectory CSV for trajectory: "
                   "file")


def _trajectory_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins bag trajectory``."""
    parser.add_argument("bag", type=Path, metavar="BAG", help="bag directory")
    parser.add_argument("--topic", required=True,
                        help="the pose topic (nav_msgs/Odometry or geometry_msgs/PoseStamped)")
    parser.add_argument("--out", "-o", type=Path, required=True, metavar="FILE",
                        help="the trajectory CSV to write (shared.trajectory_file)")
    parser.add_argument("--origin", type=paths.origin_arg, metavar="LAT_DEG,LON_DEG,H_M",
                        help="origin of the poses' local ENU frame (default: the start "
                             "position of the scenario stored in the bag)")


def _trajectory(args: argparse.Namespace) -> int:
    """Run ``rins bag trajectory``; return the exit status."""
    path, n = bag_trajectory(args.bag, args.topic, args.out, args.origin)
    print(f"rins bag trajectory: {n} samples of {args.topic} -> {path}", file=sys.stderr)
    return 0

IMPORT_HELP = "an IMU's text or CSV log (time, gyro, accelerometer) as a rosbag2 bag"
"""One-line help of ``rins bag import``."""


def _import_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``rins bag import``."""
    parser.add_argument("file", metavar="FILE", type=paths.path_arg,
                        help="the log: one line per sample, a header line naming the columns")
    parser.add_argument("--out", required=True, type=paths.path_arg, metavar="BAG",
                        help="the bag directory to create")
    parser.add_argument("--columns", metavar="T,GX,GY,GZ,AX,AY,AZ",
                        help="the time, gyro and accelerometer columns: header names or "
                             "1-based numbers (default: found by the header's names)")
    parser.add_argument("--units", metavar="GYRO,ACCEL",
                        help="rad/s|deg/s|deg/h,m/s^2|g (default rad/s,m/s^2); with --kind "
                             "increment rad|deg,m/s (default rad,m/s)")
    parser.add_argument("--kind", choices=("rate", "increment"), default="rate",
                        help="rates and specific forces (default), or increments over the "
                             "interval since the previous line")
    parser.add_argument("--axes", default="frd", metavar="AXES",
                        help="the logger's axes onto the sensor frame, as nav.imu_axes: frd "
                             "(default), flu, rfu or e.g. 'y,x,-z'")
    parser.add_argument("--time-unit", choices=tuple(import_log.TIME_UNITS), default="s",
                        help="unit of the time column (default s)")
    parser.add_argument("--topic", default="/imu/data", help="topic (default /imu/data)")
    parser.add_argument("--frame-id", default="imu_link",
                        help="header.frame_id (default imu_link; shared.sensor_frame_id)")


def _import(args: argparse.Namespace) -> int:
    """Run ``rins bag import``; return the exit status.

    Raises
    ------
    BagError, ConfigError
    """
    paths.input_file(args.file, "FILE")
    paths.new_dir(args.out, "--out")
    if not args.topic.startswith("/") or " " in args.topic:
        raise ConfigError(f"--topic {args.topic!r}: expected an absolute topic name "
                          "(e.g. /imu/data)")
    log = import_log.read_log(args.file, columns=args.columns, units=args.units,
                              kind=args.kind, axes=args.axes, time_unit=args.time_unit)
    custom = {"rins.import": (f"{args.file} ({args.kind}, units "
                              f"{args.units or 'default'}, axes {args.axes}, columns "
                              f"{','.join(log.columns)}) stored in the sensor frame S (FRD)")}
    out = import_log.write_imu_bag(args.out, log, topic=args.topic, frame_id=args.frame_id,
                                   custom=custom)
    span = (log.t_ns[-1] - log.t_ns[0]) * 1e-9
    rate = (log.t_ns.shape[0] - 1) / span if span > 0 else 0.0
    print(f"rins bag import: {log.t_ns.shape[0]} samples ({span:.3f} s, {rate:.4g} Hz mean) "
          f"from {args.file} (columns {', '.join(log.columns)}) into {out} ({args.topic}, "
          f"frame_id {args.frame_id}, sensor frame FRD"
          + ("; mean rates of the increments: navigate with nav.imu_output increment"
             if args.kind == "increment" else "") + ")", file=sys.stderr)
    return 0


#: Command -> (one-line help, declare its options, run it). Order is ``rins bag --help``'s.
COMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None],
                          Callable[[argparse.Namespace], int]]] = {
    "info": (INFO_HELP, _info_arguments, _info),
    "recover": (RECOVER_HELP, _recover_arguments, _recover),
    "export": (EXPORT_HELP, _export_arguments, _export),
    "trajectory": (TRAJECTORY_HELP, _trajectory_arguments, _trajectory),
    "import": (IMPORT_HELP, _import_arguments, _import),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bag commands as sub-parsers."""
    sub = parser.add_subparsers(dest="bag_command", metavar="COMMAND", title="commands")
    sub.required = True
    for name, (help_text, declare, run_command) in COMMANDS.items():
        cmd = sub.add_parser(name, help=help_text, description=help_text)
        declare(cmd)
        cmd.set_defaults(bag_run=run_command)


def run(args: argparse.Namespace) -> int:
    """Run the chosen bag command; return its exit status."""
    return args.bag_run(args)
