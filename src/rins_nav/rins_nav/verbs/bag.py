"""``rins bag COMMAND``: the bag tools, a module each.

Each command's module (in :data:`COMMANDS`) exposes ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``, like a verb of :mod:`rins_nav.cli`; a
command whose module does not exist is not offered.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util

#: Command -> module. Order is the order shown in ``rins bag --help``.
COMMANDS: dict[str, str] = {
    "info": "rins_nav.bag.info",
    "recover": "rins_nav.bag.recover",
    "export": "rins_nav.bag.export",
    "trajectory": "rins_nav.bag.trajectory",
    "import": "rins_nav.bag.import_log",
}


def _available() -> dict[str, object]:
    mods = {}
    for name, path in COMMANDS.items():
        if importlib.util.find_spec(path) is not None:
            mods[name] = importlib.import_module(path)
    return mods


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the bag commands as sub-parsers."""
    sub = parser.add_subparsers(dest="bag_command", metavar="COMMAND", title="commands")
    sub.required = True
    for name, mod in _available().items():
        cmd = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(cmd)
        cmd.set_defaults(bag_run=mod.run)


def run(args: argparse.Namespace) -> int:
    """Run the chosen bag command; return its exit status."""
    return args.bag_run(args)
