"""Fault injection for the hostile-input tests: a file system that fills up, hostile YAML.

:func:`small_fs` mounts a tmpfs of a few hundred KiB (root only, as the suite runs here and
in CI; elsewhere the tests that need it skip, naming why), so that a command's writes meet
``ENOSPC`` for real, from the kernel, at whatever write comes first.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest


def can_mount() -> str | None:
    """None when this process may mount a tmpfs, else why not."""
    if os.geteuid() != 0:
        return "mounting a small tmpfs needs root"
    return None


@contextmanager
def small_fs(path: Path, size_kib: int) -> Iterator[Path]:
    """A tmpfs of ``size_kib`` KiB mounted at ``path`` (created), unmounted on the way out.

    Skips the test when the mount is not allowed here.
    """
    why = can_mount()
    if why:
        pytest.skip(why)
    path.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kib}k,mode=0755",
                           "rins-test-full", str(path)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True, check=False)


def fill(path: Path, leave_bytes: int = 0) -> None:
    """Fill the file system of ``path`` until at most ``leave_bytes`` are free."""
    st = os.statvfs(path)
    free = st.f_bavail * st.f_frsize - leave_bytes
    if free <= 0:
        return
    with open(path / ".filler", "wb") as f:
        try:
            f.write(b"\0" * free)
            f.flush()
        except OSError:
            pass


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """A YAML flow value of ``width ** levels`` scalars written in a few hundred bytes.

    Level i is a list of ``width`` copies of level i - 1: the first written out with an
    anchor, the others aliases of it (the "billion laughs", inside one value, so that it
    fits a parameter file's value or a ``--set`` item).
    """
    value = "&a0 [" + ", ".join(["1.0"] * width) + "]"
    for i in range(1, levels):
        value = f"&a{i} [{value}, " + ", ".join([f"*a{i - 1}"] * (width - 1)) + "]"
    return value
