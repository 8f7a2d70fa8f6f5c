"""The path options of the verbs, checked before any work starts.

Every verb takes its path options through :func:`path_arg` (an empty string is refused by
the parser instead of meaning the current directory) and checks them at the top of its
``run`` with :func:`output_dir` (a directory the verb writes files into: created, then a
file is written and removed in it), :func:`new_dir` (a directory the verb creates, such as a
bag: it must not exist and its parent must take a new entry) or :func:`input_file`, so that
a path that cannot work is a one-line :class:`rins_sim.errors.ConfigError` (exit status 2)
before a simulation, a node or a recorder has started: a name too long for the file system
(``ENAMETOOLONG``) included.

A directory checked by :func:`output_dir` is also held by the command until it ends (an
``flock`` on the directory itself, so nothing is left in it): a second command writing into
the same directory at the same time is refused on one line instead of interleaving its
files with the first one's (two ``rins sim --out runs/a`` wrote one ``errors.csv``).
"""

from __future__ import annotations

import argparse
import errno
import fcntl
import math
import os
import tempfile
from pathlib import Path

from rins_sim.errors import ConfigError

__all__ = ["path_arg", "output_dir", "new_dir", "input_file", "hold", "release"]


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


_HELD: dict[str, int] = {}
"""Directories this process holds (resolved path -> descriptor), until it ends."""


def hold(directory: Path, option: str) -> None:
    """Hold ``directory`` for this process: an ``flock`` that another command's refuses.

    The lock lives on an open descriptor of the directory and ends with the process (or
    :func:`release`); one process may hold a directory twice (``rins run``'s log folder).

    Raises
    ------
    ConfigError
        If another process holds it.
    """
    key = os.path.realpath(directory)
    if key in _HELD:
        return
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ConfigError(f"{option} {directory}: another rins command is writing there now "
                          "(a directory takes one command at a time); wait for it to end or "
                          "choose another directory") from None
    _HELD[key] = fd


def release(directory: Path) -> None:
    """Let go of a directory held by :func:`hold` (a library caller's, e.g. a test)."""
    fd = _HELD.pop(os.path.realpath(directory), None)
    if fd is not None:
        os.close(fd)


def _exists(p: Path, option: str) -> bool:
    """``p.exists()``, with a name the file system cannot take as a ConfigError."""
    try:
        return p.exists() or p.is_symlink()
    except OSError as exc:  # ENAMETOOLONG, ELOOP ...: Path.exists() raises those
        raise ConfigError(f"{option} {_short(p)}: cannot use this path: {_reason(exc)}"
                          + _limits(exc)) from None


def _short(p: Path) -> str:
    text = str(p)
    return text if len(text) <= 120 else f"{text[:60]}...{text[-40:]} ({len(text)} characters)"


def _limits(exc: OSError) -> str:
    if exc.errno != errno.ENAMETOOLONG:
        return ""
    return " (a name is at most 255 bytes, a path at most 4095 here)"


def output_dir(path: str | Path, option: str, exclusive: bool = True) -> Path:
    """Create the directory a verb writes its files into and check that it takes a file.

    Parameters
    ----------
    path : str or Path
    option : str
        The option as the user typed it (``--out``), for the message.
    exclusive : bool
        Hold the directory for this process (:func:`hold`); False for a folder that others
        share (the parent of a ready file).

    Returns
    -------
    Path

    Raises
    ------
    ConfigError
        For an empty path, a path that is a file, a name too long, a directory that cannot
        be created or written (read-only place, permissions, a file in the way), or one that
        another rins command is writing into.
    """
    if not str(path).strip():
        raise ConfigError(f"{option}: an empty path is not allowed; give a directory")
    p = Path(path)
    if _exists(p, option) and not p.is_dir():
        raise ConfigError(f"{option} {p}: exists and is not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        _probe(p)
    except OSError as exc:
        raise ConfigError(f"{option} {_short(p)}: cannot write there: {_reason(exc)}"
                          + _limits(exc)) from None
    if exclusive:
        hold(p, option)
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
    if _exists(p, option):
        raise ConfigError(f"{p}: exists already; {what} is never overwritten (choose a new "
                          f"{option} directory)")
    parent = p.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        _probe(parent)
    except OSError as exc:
        raise ConfigError(f"{option} {_short(p)}: cannot create it in {_short(parent)}: "
                          f"{_reason(exc)}{_limits(exc)}") from None
    return p


def input_file(path: str | Path, option: str) -> Path:
    """Check that a file the verb reads exists and is readable.

    Raises
    ------
    ConfigError
    """
    p = Path(path)
    if not _exists(p, option):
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
