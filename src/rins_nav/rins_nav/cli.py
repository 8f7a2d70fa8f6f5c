"""The ``rins`` command: one entry point carrying the user-facing verbs.

Each verb lives in its own module, named in :data:`VERBS`, which exposes

``add_arguments(parser: argparse.ArgumentParser) -> None``
    declare the verb's options on its sub-parser, and
``run(args: argparse.Namespace) -> int``
    do the work and return the exit status.

A verb whose module does not exist (not written yet) is left out of ``rins --help``. A verb
whose module exists but fails to import is also left out of the verb list, and is named with
the reason in the help's closing lines; calling it is an error.

Exit status: whatever the verb returns; 2 for a usage error (unknown verb, bad option) and
for any :class:`rins_sim.errors.RinsError`, which is printed as
``rins <verb>: error: <message>`` without a traceback; 130 on Ctrl-C; 141 (128 + SIGPIPE,
what a shell reports for ``yes | head``) when the reader of stdout went away
(``rins bag info --json | head``): the verb stops quietly, stdout is pointed at
``/dev/null`` so that nothing is reported at exit, and no traceback is printed; 1 when the
machine refused a write or a read (an ``OSError``: a full file system, a quota, an I/O
error), printed on one line naming the file or the verb's output option.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType

import rins_nav
from rins_sim.errors import RinsError
from rins_sim.ros import env as ros_env

PROG = "rins"

#: Exit status for usage errors and :class:`RinsError` (the argparse convention).
EXIT_USAGE = 2
#: Exit status after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: Exit status when stdout was closed by its reader (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141

#: Verb name -> (module path, one-line help). Order is the order shown in ``--help``.
VERBS: dict[str, tuple[str, str]] = {
    "sim": ("rins_nav.verbs.sim",
            "simulate a scenario offline (no DDS): summary.json, errors.csv"),
    "run": ("rins_nav.verbs.run", "the live pipeline over DDS, CINS beside RINS"),
    "record": ("rins_nav.verbs.record", "record the pipeline's topics to a rosbag2 (MCAP) bag"),
    "replay": ("rins_nav.verbs.replay",
               "replay a bag live (with /clock) or re-navigate it offline"),
    "report": ("rins_nav.verbs.report",
               "the paper's cases and beyond: figures, effect tables, html"),
    "bag": ("rins_nav.verbs.bag", "bag tools: info (topics, counts, scenario) and more"),
    "campaign": ("rins_nav.verbs.campaign",
                 "Monte Carlo over an IMU population and schemes, on Dask"),
    "allan": ("rins_nav.verbs.allan",
              "Allan deviation of an IMU: ARW/VRW, bias instability, RRW"),
}


@dataclass(frozen=True)
class Verb:
    """A loaded verb.

    Attributes
    ----------
    name : str
        The verb as typed on the command line.
    help : str
        One-line description shown in ``rins --help``.
    add_arguments : Callable[[argparse.ArgumentParser], None]
        Declares the verb's options.
    run : Callable[[argparse.Namespace], int]
        Runs the verb; returns the exit status.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


def _module_exists(module_path: str) -> bool:
    """Tell whether a module can be found, without importing it (parents are imported)."""
    try:
        return importlib.util.find_spec(module_path) is not None
    except ModuleNotFoundError:
        return False


def load_verbs(
    table: Mapping[str, tuple[str, str]], names: Sequence[str] | None = None
) -> tuple[dict[str, Verb], dict[str, str]]:
    """Import the modules of a verb table.

    Parameters
    ----------
    table : Mapping[str, tuple[str, str]]
        Verb name -> (module path, help), like :data:`VERBS`.
    names : Sequence[str], optional
        Load only these verbs (those not in ``table`` are ignored); default all.

    Returns
    -------
    verbs : dict[str, Verb]
        The verbs whose module imported and exposes ``add_arguments`` and ``run``.
    broken : dict[str, str]
        Verb name -> reason, for verbs whose module exists but could not be used.
        Verbs whose module does not exist appear in neither.
    """
    verbs: dict[str, Verb] = {}
    broken: dict[str, str] = {}
    for name, (module_path, help_text) in table.items():
        if names is not None and name not in names:
            continue
        if not _module_exists(module_path):
            continue
        try:
            module: ModuleType = importlib.import_module(module_path)
        except Exception as exc:  # noqa: BLE001  (reported, not hidden)
            broken[name] = f"{module_path}: {type(exc).__name__}: {exc}"
            continue
        add_arguments = getattr(module, "add_arguments", None)
        run = getattr(module, "run", None)
        if not callable(add_arguments) or not callable(run):
            broken[name] = f"{module_path} does not define add_arguments() and run()"
            continue
        verbs[name] = Verb(name, help_text, add_arguments, run)
    return verbs, broken


def build_parser(verbs: Mapping[str, Verb], broken: Mapping[str, str]) -> argparse.ArgumentParser:
    """Build the ``rins`` argument parser with one sub-parser per loaded verb.

    Parameters
    ----------
    verbs : Mapping[str, Verb]
        The verbs to offer.
    broken : Mapping[str, str]
        Verbs that exist but cannot be loaded, named in the help's epilog.

    Returns
    -------
    argparse.ArgumentParser
        The parser; the chosen verb is stored as ``args.verb``.
    """
    epilog = None
    if broken:
        lines = [f"  {name}: {reason}" for name, reason in broken.items()]
        epilog = "unavailable verbs (their module failed to load):\n" + "\n".join(lines)
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "rins: simulate a rotary inertial navigation system (ROS 2 Jazzy) and compare "
            "rotary (RINS) with conventional strapdown (CINS) navigation."
        ),
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {rins_nav.__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB", title="verbs")
    sub.required = True
    for verb in verbs.values():
        verb_parser = sub.add_parser(verb.name, help=verb.help, description=verb.help)
        verb.add_arguments(verb_parser)
    return parser


def _first_positional(argv: Sequence[str]) -> str | None:
    """Return the first argument that is not an option (the verb, if one was given)."""
    for arg in argv:
        if arg == "--":
            return None
        if not arg.startswith("-"):
            return arg
    return None


def main(
    argv: Sequence[str] | None = None, verb_table: Mapping[str, tuple[str, str]] | None = None
) -> int:
    """Run the ``rins`` command.

    Parameters
    ----------
    argv : Sequence[str], optional
        Arguments after the program name; defaults to ``sys.argv[1:]``.
    verb_table : Mapping[str, tuple[str, str]], optional
        Verb table to use instead of :data:`VERBS` (tests inject their own).

    Returns
    -------
    int
        The exit status.
    """
    ros_env.apply()  # every process a verb starts inherits the loopback-only DDS settings
    args_in = list(sys.argv[1:] if argv is None else argv)
    table = VERBS if verb_table is None else verb_table
    # Import only the requested verb's module when one is named, so that a verb does not pay
    # for (or break because of) the imports of the others; load all for help and errors.
    first = _first_positional(args_in)
    verbs, broken = load_verbs(table, [first] if first in table else None)
    if first in broken:
        print(
            f"{PROG} {first}: error: verb unavailable: {broken[first]}",
            file=sys.stderr,
        )
        return EXIT_USAGE
    if first is not None and first not in verbs:
        verbs, broken = load_verbs(table)
    parser = build_parser(verbs, broken)
    if first is not None and first not in verbs:
        available = ", ".join(verbs) if verbs else "none yet"
        parser.print_usage(sys.stderr)
        print(f"{PROG}: error: unknown verb {first!r} (available: {available})", file=sys.stderr)
        return EXIT_USAGE
    try:
        args = parser.parse_args(args_in)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    verb = verbs[args.verb]
    try:
        status = verb.run(args)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
    except RinsError as exc:
        print(f"{PROG} {verb.name}: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG} {verb.name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # the machine's, not the input's: a full disk, a quota, I/O
        print(f"{PROG} {verb.name}: error: {os_error_text(exc, args)}", file=sys.stderr)
        return EXIT_FAILURE
    return 0 if status is None else int(status)


#: Exit status when the machine refused what a verb had to do (a full file system, a quota,
#: an I/O error): not a usage error (2), the input was fine.
EXIT_FAILURE = 1

#: Options that name where a verb writes, most specific first: an error without a file
#: name (a write that found the disk full carries none) names the option's value.
OUTPUT_OPTIONS = ("out", "record", "log_dir")


def os_error_text(exc: OSError, args: argparse.Namespace | None = None) -> str:
    """One line for an ``OSError``: the file (or the verb's output), the reason, errno's name.

    ``No space left on device [ENOSPC]: writing under --out runs/a (what was written before
    stays there)``.
    """
    import errno

    name = errno.errorcode.get(exc.errno or 0, "")
    reason = (exc.strerror or str(exc)) + (f" [{name}]" if name else "")
    if exc.filename is not None:
        where = f"{exc.filename}"
        if exc.filename2 is not None:
            where += f" -> {exc.filename2}"
        return f"{where}: {reason}"
    for opt in OUTPUT_OPTIONS:
        value = getattr(args, opt, None) if args is not None else None
        if value is not None:
            flag = "--" + opt.replace("_", "-")
            return (f"{reason}: writing under {flag} {value} (what was written before "
                    "stays there)")
    return reason


def one_line(text: str) -> str:
    """An error message on one line (a library's multi-line text joined with ``; ``)."""
    if "\n" not in text:
        return text
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush cannot fail."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # not a file (captured in a test)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


if __name__ == "__main__":
    sys.exit(main())
