"""SIGTERM and Ctrl-C as a clean stop of a command (exit 130), wherever the signal lands.

Python runs a signal handler in the main thread between two bytecodes of whatever it is
doing, and a handler that raises ``KeyboardInterrupt`` raises it there. In three places
that does harm:

* inside a garbage-collector callback (Dask's scheduler installs one in the client of a
  local cluster) or a ``__del__``, the exception is printed as "Exception ignored" and
  lost, and the command goes on to the end;
* inside an import, it leaves the module half-initialized;
* out of source run by ``exec`` (dataclasses build their methods so), CPython marks the
  interrupt as unhandled and ends the process by SIGINT after the command has handled it
  (status -2 instead of 130).

Inside :func:`stop_on_signals` the handler records the request and raises only where it
does no harm; elsewhere the command's next :func:`check` raises it (between its steps, at
every progress report, at every message it publishes).
"""

from __future__ import annotations

import gc
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_REQUESTED = threading.Event()
_ACTIVE = threading.Event()  # inside stop_on_signals
_ENTRY: list[FrameType] = []  # the frames that entered stop_on_signals, innermost last


def requested() -> bool:
    """A SIGTERM or SIGINT has asked this command to stop."""
    return _REQUESTED.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a signal has asked the command to stop.

    Only inside :func:`stop_on_signals`; outside it (a library call from a test) nothing.
    """
    if _ACTIVE.is_set() and _REQUESTED.is_set():
        raise KeyboardInterrupt


def _harmful(frame: FrameType | None) -> bool:
    """``frame`` or a caller of it is a gc callback, an import or exec'd source.

    Only the command's own frames count, up to the one that entered
    :func:`stop_on_signals`: what called the command (``python -c``, a test runner's worker
    that exec'd its own source) is not where the signal landed.
    """
    entry = _ENTRY[-1] if _ENTRY else None
    codes = set()
    for cb in gc.callbacks:
        code = getattr(getattr(cb, "__func__", cb), "__code__", None)
        if code is not None:
            codes.add(code)
    while frame is not None and frame is not entry:
        name = frame.f_code.co_filename
        if frame.f_code in codes or name == "<string>" or name.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _handler(signum: int, frame: FrameType | None) -> None:
    _REQUESTED.set()
    if not _harmful(frame):
        raise KeyboardInterrupt


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """While inside: SIGTERM, and SIGINT unless it is ignored, stop the command.

    An ignored SIGINT (a background job of a non-interactive shell) stays ignored, the Unix
    rule. The handlers before are restored on the way out; a request left from an earlier
    command in this process is forgotten on the way in.
    """
    _REQUESTED.clear()
    _ENTRY.append(sys._getframe(2))  # past contextlib's __enter__: the with statement's frame
    previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, _handler)}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _handler)
    _ACTIVE.set()
    try:
        yield
    finally:
        _ACTIVE.clear()
        _ENTRY.pop()
        for s, h in previous.items():
            signal.signal(s, h)
