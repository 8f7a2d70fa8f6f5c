"""The path options of the verbs, checked before any work starts.

Every verb takes its path options through :func:`path_arg` (an empty string is refused by
the parser instead of meaning the current directory) and checks them at the top of its
``run`` with :func:`output_dir` (a directory the verb writes files into: created, then a
file is written and removed in it), :func:`new_dir` (a directory the verb creates, such as a
bag: it must not exist and its parent must take a new entry) or :func:`input_file`, so that
a path that cannot work is a one-line :class:`rins_sim.errors.ConfigError` (exit status 2)
before a simulation, a node or a recorder has started.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from pathlib import Path

from rins_sim.errors import ConfigError

__all__ = ["path_arg", "output_dir", "new_dir", "input_file"]


def path_arg(text: str) -> Path:
    """``type=`` of a path option: a Path, refusing the empty string (argparse error)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path is not allowed (it would mean the "
                                         "current directory); give a path")
    return Path(text)


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _probe(directory: Path) -> None:
    """Create and remove a file in ``directory`` (raises OSError when that fails)."""
    fd, name = tempfile.mkstemp(prefix=".rins-write-test-", dir=directory)
    os.close(fd)
    os.unlink(name)


def output_dir(path: str | Path, option: str) -> Path:
    """Create the directory a verb writes its files into and check that it takes a file.

    Parameters
    ----------
    path : str or Path
    option : str
        The option as the user typed it (``--out``), for the message.

    Returns
    -------
    Path

    Raises
    ------
    ConfigError
        For an empty path, a path that is a file, or a directory that cannot be created or
        written (read-only place, permissions, a file in the way).
    """
    if not str(path).strip():
        raise ConfigError(f"{option}: an empty path is not allowed; give a directory")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"{option} {p}: exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        _probe(p)
    except OSError as exc:
        raise ConfigError(f"{option} {p}: cannot write there: {_reason(exc)}") from None
    return p


def new_dir(path: str | Path, option: str, what: str = "a bag") -> Path:
    """Check a directory the verb will create (a bag): new, in a place that takes it.

    The parent directories are created; the directory itself is not.

    Raises
    ------
    ConfigError
        For an empty path, an existing path (never overwritten), or a parent that cannot
        be created or written.
    """
    if not str(path).strip():
        raise ConfigError(f"{option}: an empty path is not allowed; give a new directory")
    p = Path(path)
    if p.exists() or p.is_symlink():
        raise ConfigError(f"{p}: exists already; {what} is never overwritten (choose a new "
                          f"{option} directory)")
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        _probe(parent)
    except OSError as exc:
        raise ConfigError(f"{option} {p}: cannot create it in {parent}: {_reason(exc)}"
                          ) from None
    return p


def input_file(path: str | Path, option: str) -> Path:
    """Check that a file the verb reads exists and is readable.

    Raises
    ------
    ConfigError
    """
    p = Path(path)
    if not p.exists():
        raise ConfigError(f"{option} {p}: no such file")
    if p.is_dir():
        raise ConfigError(f"{option} {p}: is a directory, expected a file")
    if not os.access(p, os.R_OK):
        raise ConfigError(f"{option} {p}: cannot read it: permission denied")
    return p


def origin_arg(text: str) -> tuple[float, float, float]:
    """``LAT_DEG,LON_DEG,H_M`` (an argparse type): a WGS-84 origin of a local ENU frame."""
    try:
        lat, lon, h = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected LAT_DEG,LON_DEG,H_M (three numbers)") from None
    if not (all(math.isfinite(v) for v in (lat, lon, h)) and abs(lat) <= 89.9
            and abs(lon) <= 180.0):
        raise argparse.ArgumentTypeError(f"{text!r}: latitude within +-89.9 deg, longitude "
                                         "within +-180 deg, all finite")
    return lat, lon, h
