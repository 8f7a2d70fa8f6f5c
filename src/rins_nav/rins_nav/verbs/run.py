"""``rins run``: the options of the live pipeline, turned into a :class:`Pipeline`.

What the pipeline does (stacks, clock, isolation, no orphans) is documented in
:mod:`rins_nav.live.pipeline`.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from rins_nav.live.pipeline import (
    DEFAULT_PARAMS,
    DOMAIN_ENV,
    MODES,
    STALL_S,
    Pipeline,
    claim_run_domain,
    stack_scenario,
)
from rins_nav.verbs import paths, scenario_args
from rins_sim.errors import ConfigError
from rins_sim.ros import env as ros_env
from rins_sim.world.scenario import load_scenario


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``rins run``."""
    parser.add_argument("--params", default=None, metavar="FILE", type=paths.path_arg,
                        help=f"scenario file (ROS 2 parameter-file YAML); default "
                             f"{DEFAULT_PARAMS}")
    scenario_args.add_scenario_arguments(parser, "imu.rate_hz=400.0")
    speed = parser.add_mutually_exclusive_group()
    speed.add_argument("--rate", type=float, default=None, metavar="R",
                       help="real-time factor of the /clock the nodes run on (default 1.0; "
                            "10.0 runs ten times faster than real time)")
    speed.add_argument("--wall-clock", action="store_true",
                       help="no /clock: the simulators pace themselves by wall time")
    parser.add_argument("--mode", choices=("both", *MODES), default="both",
                        help="navigation stacks to run (default both, side by side)")
    parser.add_argument("--record", default=None, metavar="DIR", type=paths.path_arg,
                        help="also record the run's topics to a bag (rins record)")
    parser.add_argument("--log-dir", default=None, metavar="DIR", type=paths.path_arg,
                        help="where the children's output goes (default log/run/<stamp>)")
    parser.add_argument("--quiet", action="store_true", help="no live status line")
    parser.add_argument("--stall-s", type=float, default=STALL_S, metavar="S",
                        help="a stack whose navigation rows stop for this long [s, wall "
                             f"clock] ends the run with an error naming it (default "
                             f"{STALL_S:g})")
    parser.add_argument("--no-plot", action="store_true",
                        help="do not write errors.png (nor the errors_<mode>.csv it is drawn "
                             "from)")
    parser.add_argument("--domain-id", type=int, default=None, metavar="N",
                        help=f"ROS domain of the run (0..{ros_env.DOMAIN_MAX}); default "
                             f"${DOMAIN_ENV} if set, else a free one in "
                             f"{ros_env.RUN_DOMAIN_MIN}..{ros_env.RUN_DOMAIN_MAX}")


def _find_params(arg: str | None) -> Path:
    if arg is not None:
        return Path(arg)
    p = Path(DEFAULT_PARAMS)
    if p.exists():
        return p
    root = os.environ.get("RINS_ROOT")
    if root and (Path(root) / DEFAULT_PARAMS).exists():
        return Path(root) / DEFAULT_PARAMS
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``rins run``; return the exit status.

    Raises
    ------
    ConfigError
        For a bad option or scenario (printed by the ``rins`` command, exit 2).
    """
    params = _find_params(args.params)
    labelled = scenario_args.labelled_overrides(args)
    overrides = [item for item, _ in labelled]
    rate = 1.0 if args.rate is None else float(args.rate)
    if not (math.isfinite(rate) and 0.001 <= rate <= 10000.0):
        raise ConfigError(f"--rate: expected a real-time factor in [0.001, 10000.0], got "
                          f"{args.rate!r}")
    if not (math.isfinite(args.stall_s) and args.stall_s > 0.0):
        raise ConfigError(f"--stall-s: expected a positive number of seconds, got "
                          f"{args.stall_s!r}")
    modes = MODES if args.mode == "both" else (args.mode,)
    scenario = load_scenario(params, labelled)
    stacks = {m: stack_scenario(scenario, m, params, overrides) for m in modes}
    domain = claim_run_domain(args.domain_id)  # refused before anything is created
    try:
        if args.record is not None:
            paths.new_dir(args.record, "--record")
        if args.log_dir is not None:
            paths.output_dir(args.log_dir, "--log-dir")
        runner = Pipeline(params, overrides, scenario, stacks, rate=None if args.wall_clock
                          else rate, record=args.record, log_dir=args.log_dir,
                          quiet=args.quiet, domain=domain, stall_s=args.stall_s,
                          plot=not args.no_plot)
        if args.log_dir is None:
            paths.output_dir(runner.log_dir, "the log directory (--log-dir)")
        scenario_args.warn(scenario, "rins run")
        return runner.run()
    finally:
        domain.release()
