"""Where a verb's figure is drawn: a helper process made as the verb starts, or the verb's own.

matplotlib costs about half a second of CPU to import and its first figure more than the
next; a run of a few seconds would pay that at its end. A :class:`Plotter` made as a verb
starts forks a helper process which imports matplotlib and builds the empty panels of
``errors.png`` (:func:`rins_nav.report.run_plots.errors_skeleton`) while the verb imports
its own modules and runs: with its own interpreter lock, on the core the start-up leaves
idle. At the end the verb sends the rows to draw (:mod:`rins_nav.report.run_rows`) and
waits for the PNG; the helper then waits for the next figure or the end.

The helper ends when the plotter is closed, when the verb's process ends (its end of the
pipe closes; on Linux the kernel also kills it when its parent dies), and it ignores
Ctrl-C (the verb handles that and closes it). ``fork=False`` (``rins run``, whose process
holds DDS threads, which must not be forked) draws in the verb's process instead, with
matplotlib imported by a background thread meanwhile.
"""

from __future__ import annotations

import ctypes
import importlib
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.report import run_plots
from rins_nav.report.run_rows import Solution, StackErrors

JOIN_S = 2.0
"""Longest wait for an idle helper to exit once asked [s]; then it is killed (one still
importing matplotlib, or drawing for a verb that stopped, is killed at once)."""


def import_in_background(module: str) -> threading.Thread:
    """Start importing ``module`` in a daemon thread.

    A later import of it waits for the thread's to finish (Python's import lock) or, if
    that one failed, raises the error itself.
    """

    def _load() -> None:
        try:
            importlib.import_module(module)
        except Exception:  # noqa: S110 - the main thread's import reports it
            pass

    th = threading.Thread(target=_load, name=f"import {module}", daemon=True)
    th.start()
    return th


def _die_with_parent() -> None:
    """Linux: SIGKILL from the kernel when the parent dies (PR_SET_PDEATHSIG)."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


PART_B = (4, 5, 6, 7, 8)
"""The panels of ``errors.png`` the second helper draws (velocity E and D, position); the
first draws the four others, the title, the legend and the note, and writes the PNG."""


def _draw(kind: str, args: tuple[Any, ...], kwargs: dict[str, Any],
          skeleton: Any) -> run_plots.Drawn:
    if kind == "errors":
        return run_plots.errors_figure(*args, skeleton=skeleton, **kwargs)
    return run_plots.solution_figure(*args, **kwargs)


def _fork_part(skeleton: Any) -> tuple[Any, int] | None:  # pragma: no cover - in the helper
    """Fork the second helper, which holds a copy of the skeleton and draws :data:`PART_B`.

    Returns its pipe and pid, or None when it cannot fork.
    """
    a_end, b_end = multiprocessing.Pipe()
    try:
        pid = os.fork()
    except OSError:
        a_end.close()
        b_end.close()
        return None
    if pid == 0:
        try:
            a_end.close()
            _die_with_parent()
            msg = b_end.recv()
            if msg is not None:
                args, kwargs = msg
                d = run_plots.errors_figure(*args, skeleton=skeleton, panels=PART_B,
                                            decorations=False, to_buffer=True, **kwargs)
                b_end.send(("ok", d.rgba, d.lines))
        except BaseException as exc:  # noqa: BLE001 - the first helper draws it alone then
            try:
                b_end.send(("error", f"{type(exc).__name__}: {exc}"))
            except Exception:  # noqa: BLE001,S110
                pass
        finally:
            os._exit(0)
    b_end.close()
    return a_end, pid


def _end_part(part: tuple[Any, int] | None) -> None:  # pragma: no cover - in the helper
    """Ask the second helper to end and reap it."""
    if part is None:
        return
    conn, pid = part
    try:
        conn.send(None)
    except (OSError, BrokenPipeError):
        pass
    conn.close()
    os.waitpid(pid, 0)


def _errors_in_two(args: tuple[Any, ...], kwargs: dict[str, Any], skeleton: Any,
                   part: tuple[Any, int]) -> run_plots.Drawn:  # pragma: no cover - helper
    """``errors.png`` drawn by both helpers at once, their two images put together."""
    conn, _pid = part
    conn.send((args, kwargs))
    d = run_plots.errors_figure(*args, skeleton=skeleton,
                                panels=[i for i in range(9) if i not in PART_B],
                                decorations=True, to_buffer=True, **kwargs)
    try:
        reply = conn.recv()
    except (EOFError, OSError):
        reply = ("error", "the second drawing process ended")
    if reply[0] != "ok":  # draw it all here
        return run_plots.errors_figure(*args, **kwargs)
    _ok, rgba_b, lines_b = reply
    # each part is white where the other draws (the panels do not overlap): the darker of
    # the two pixels is the drawn one
    rgb = np.minimum(d.rgba[..., :3], rgba_b[..., :3])
    d.lines.update(lines_b)
    st = run_plots.style()
    st.save_rgba(rgb, d.path, dpi=d.figure.dpi,
                 metadata=run_plots.png_metadata(kwargs.get("title", ""), d.note),
                 pil_kwargs=run_plots.PNG_OPTIONS)
    d.rgba = None
    return d


def _serve(conn: Any, parent_end: Any, parent: int) -> None:  # pragma: no cover - child
    """The helper: matplotlib and the skeleton first, then one figure per request."""
    parent_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    if os.getppid() != parent:
        return
    skeleton = part = None
    try:
        skeleton = run_plots.errors_skeleton()
        part = _fork_part(skeleton)
    except Exception:  # noqa: BLE001,S110 - the request reports it (drawn without one)
        pass
    ready = time.perf_counter()
    try:
        while True:
            try:
                msg = conn.recv()
            except (EOFError, OSError):
                return
            if msg is None:
                return
            kind, args, kwargs, t_sent = msg
            try:
                if kind == "errors" and skeleton is not None and part is not None:
                    drawn = _errors_in_two(args, kwargs, skeleton, part)
                else:
                    drawn = _draw(kind, args, kwargs, skeleton if kind == "errors" else None)
                if kind == "errors":  # the skeleton and the second helper serve once
                    skeleton = None
                    _end_part(part)
                    part = None
                drawn.figure = None
                drawn.waited_s = max(0.0, ready - t_sent)  # one monotonic clock for both
                conn.send(("ok", drawn))
            except Exception as exc:  # noqa: BLE001 - sent to the verb, raised there
                conn.send(("error", f"{type(exc).__name__}: {exc}", traceback.format_exc()))
    finally:
        _end_part(part)


class PlotError(RuntimeError):
    """The helper could not draw a figure (the message names what failed)."""


class Plotter:
    """Draws a verb's figures (module docstring).

    Parameters
    ----------
    fork : bool
        Draw in a helper process forked now (True) or in this process (False).

    Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, fork: bool = True) -> None:
        self._proc: Any = None
        self._conn: Any = None
        self._idle = False  # the helper answered a request, so it waits for the next
        self._thread: threading.Thread | None = None
        if fork:
            try:
                ctx = multiprocessing.get_context("fork")
                self._conn, child = ctx.Pipe()
                self._proc = ctx.Process(target=_serve, args=(child, self._conn, os.getpid()),
                                         name="rins-plot", daemon=True)
                self._proc.start()
                child.close()
            except (OSError, ValueError):  # no fork here: draw in this process
                self._proc = None
        if self._proc is None:
            self._thread = import_in_background(run_plots.STYLE_MODULE)

    @property
    def forked(self) -> bool:
        """Whether a helper process draws."""
        return self._proc is not None

    def _request(self, kind: str, args: tuple[Any, ...],
                 kwargs: dict[str, Any]) -> run_plots.Drawn:
        t0 = time.perf_counter()
        if self._proc is None:
            if self._thread is not None:
                self._thread.join()
            waited = time.perf_counter() - t0
            drawn = _draw(kind, args, kwargs, None)
            drawn.waited_s = waited
        else:
            try:
                self._conn.send((kind, args, kwargs, t0))
                reply = self._conn.recv()
            except (EOFError, OSError, BrokenPipeError) as exc:
                raise PlotError(f"the drawing process ended ({exc or 'no reply'})") from None
            self._idle = True
            if reply[0] != "ok":
                raise PlotError(reply[1])
            drawn = reply[1]
        drawn.seconds = time.perf_counter() - t0
        return drawn

    def errors(self, stacks: Sequence[StackErrors], path: str | Path, *, title: str,
               subtitle: str = "") -> run_plots.Drawn:
        """:func:`rins_nav.report.run_plots.errors_figure`, drawn by the helper.

        ``seconds`` of the result is the time the caller waited.

        Raises
        ------
        PlotError
        """
        return self._request("errors", (list(stacks), Path(path)),
                             {"title": title, "subtitle": subtitle})

    def solution(self, sol: Solution, path: str | Path, *, title: str, subtitle: str = "",
                 errors: StackErrors | None = None) -> run_plots.Drawn:
        """:func:`rins_nav.report.run_plots.solution_figure`, drawn by the helper.

        Raises
        ------
        PlotError
        """
        return self._request("solution", (sol, Path(path)),
                             {"title": title, "subtitle": subtitle, "errors": errors})

    def close(self) -> None:
        """End the helper: asked when it is idle, else killed (its own helper with it)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        if self._idle:
            try:
                self._conn.send(None)
            except (OSError, BrokenPipeError):
                pass
            proc.join(JOIN_S)
        if proc.is_alive():
            proc.kill()  # the second helper gets SIGKILL from the kernel (parent death)
            proc.join(JOIN_S)
        self._conn.close()

    def __enter__(self) -> Plotter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
