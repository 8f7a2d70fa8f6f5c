"""The picture of one run: ``errors.png`` and ``solution.png``.

``rins sim``, ``rins replay --offline`` and ``rins run`` draw their run with these two
figures, in the style of :mod:`rins_nav.report.style` (the report's and the campaign's):

* :func:`errors_figure`: the attitude, velocity and position errors (estimate - truth, NED)
  over time, one panel per quantity and axis, CINS and RINS on the same axes when both
  exist, the closed form (or the open-loop view) overlaid where the run computes it, the
  filter's 1-sigma band where a filter runs;
* :func:`solution_figure`: a run without truth (a foreign bag, the node on hardware): the
  track on a local east-north map with its start and end, attitude, velocity, height, the
  filter's 1-sigma, and with a reference the errors beside it.

Both draw from CSV-shaped arrays (the columns of ``errors.csv``:
:class:`rins_nav.core.nav_errors.NavErrors`), reduced for drawing by a :class:`RowKeeper`:
every row up to :data:`MAX_POINTS`, beyond that the smallest and the largest value of each
column in every bin of consecutive rows (each drawn point is a row of the CSV; peaks and
the envelope of an oscillation survive; the figure says so). A keeper is fed as the rows
are computed or received, so memory does not grow with the run.

This module imports numpy only; matplotlib (:mod:`rins_nav.report.style`, about half a
second to import) is imported when a figure is drawn: a verb imports that module in the
background while its run goes (:func:`preload`).
"""

from __future__ import annotations

import importlib
import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rins_nav.core.nav_errors import NavErrors

FloatArray = NDArray[np.float64]

ERRORS_FIGURE = "errors.png"
SOLUTION_FIGURE = "solution.png"
MAX_POINTS = 2000
"""Rows drawn per series at most; a longer series is drawn as min/max per bin."""
LOG_RATIO = 30.0
"""A panel draws ``|error|`` on a log axis where the peaks of its series differ by more."""
QUANTITIES = ("attitude", "velocity", "position")
CHANNELS = ("N", "E", "D")
STYLE_MODULE = "rins_nav.report.style"


# ---------------------------------------------------------------------------------------------
# rows for drawing


@dataclass(frozen=True, eq=False)
class Kept:
    """The rows of a series as drawn.

    Attributes
    ----------
    t_s : ndarray, shape (m, c)
        Stamp of each kept value [s] (per column: a decimated column keeps its own rows).
    values : ndarray, shape (m, c)
        The values (SI), in the columns' order.
    rows : int
        Rows the series had.
    step : int
        Rows per bin (1: every row is drawn).
    """

    t_s: FloatArray
    values: FloatArray
    rows: int
    step: int

    @property
    def decimated(self) -> bool:
        """Whether the series is drawn as min/max per bin."""
        return self.step > 1

    def column(self, i: int) -> tuple[FloatArray, FloatArray]:
        """Stamps and values of column ``i``."""
        return self.t_s[:, i], self.values[:, i]


class RowKeeper:
    """Keeps the rows of a series for drawing, in bounded memory.

    Up to ``points`` rows (``expected_rows <= points``) every row is kept. Beyond, the rows
    are cut into bins of ``step = ceil(expected_rows / (points / 2))`` consecutive rows and
    each column keeps, per bin, its smallest and its largest value at their own stamps (in
    time order), and the last row: about ``points`` values per column, each one a row of
    the series.

    Parameters
    ----------
    expected_rows : int
        Rows the series will have (sets the bin; more rows only make more bins).
    columns : int
        Values per row (9 for the errors: attitude, velocity, position, N/E/D each).
    points : int
        Rows drawn at most.
    """

    def __init__(self, expected_rows: int, columns: int = 9, points: int = MAX_POINTS) -> None:
        self.columns = int(columns)
        self.step = 1 if expected_rows <= points else math.ceil(expected_rows / (points // 2))
        self.rows = 0
        self._t: list[FloatArray] = []
        self._v: list[FloatArray] = []
        self._pend_t = np.empty(0)
        self._pend_v = np.empty((0, self.columns))
        self._last: tuple[float, FloatArray] | None = None

    def add(self, t_s: FloatArray, values: FloatArray) -> None:
        """Append rows: stamps (n,) [s] and values (n, columns)."""
        t = np.asarray(t_s, dtype=float).reshape(-1)
        v = np.asarray(values, dtype=float).reshape(t.shape[0], self.columns)
        if not t.shape[0]:
            return
        self.rows += t.shape[0]
        self._last = (float(t[-1]), v[-1].copy())
        if self.step == 1:
            self._t.append(np.repeat(t[:, None], self.columns, axis=1))
            self._v.append(v.copy())
            return
        if self._pend_t.shape[0]:
            t = np.concatenate([self._pend_t, t])
            v = np.concatenate([self._pend_v, v])
        whole = t.shape[0] // self.step * self.step
        if whole:
            self._add_bins(t[:whole], v[:whole], self.step)
        self._pend_t, self._pend_v = t[whole:].copy(), v[whole:].copy()

    def add_errors(self, e: NavErrors) -> None:
        """Append rows of errors (the columns of ``errors.csv``)."""
        self.add(e.t_s, error_values(e))

    def _add_bins(self, t: FloatArray, v: FloatArray, size: int) -> None:
        bt, bv = minmax_bins(t, v, size)
        self._t.append(bt)
        self._v.append(bv)

    def kept(self) -> Kept:
        """The rows as drawn (the keeper can go on taking rows)."""
        t_parts, v_parts = list(self._t), list(self._v)
        if self._pend_t.shape[0]:  # the last bin, not full
            bt, bv = minmax_bins(self._pend_t, self._pend_v, self._pend_t.shape[0])
            t_parts.append(bt)
            v_parts.append(bv)
        if not t_parts:
            empty = np.empty((0, self.columns))
            return Kept(empty, empty.copy(), 0, self.step)
        t, v = np.concatenate(t_parts), np.concatenate(v_parts)
        if self.step > 1 and self._last is not None and np.any(t[-1] != self._last[0]):
            # the last row (the final errors), in every column
            t = np.concatenate([t, np.full((1, self.columns), self._last[0])])
            v = np.concatenate([v, self._last[1][None]])
        return Kept(t, v, self.rows, self.step)


def minmax_bins(t_s: FloatArray, values: FloatArray, size: int) -> tuple[FloatArray, FloatArray]:
    """The rows of the smallest and the largest value per bin and column, in time order.

    Bins are ``size`` consecutive rows.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Stamps, ``n`` a multiple of ``size``.
    values : ndarray, shape (n, c)
        NaN is skipped (a bin of NaN keeps a NaN: a gap in the line).

    Returns
    -------
    t_s, values : ndarray, shape (2 n / size, c)
    """
    c = values.shape[1]
    nb = t_s.shape[0] // size
    vv = values.reshape(nb, size, c)
    nan = np.isnan(vv)
    lo = np.argmin(np.where(nan, np.inf, vv), axis=1)
    hi = np.argmax(np.where(nan, -np.inf, vv), axis=1)
    base = (np.arange(nb) * size)[:, None]
    idx = np.stack([base + np.minimum(lo, hi), base + np.maximum(lo, hi)],
                   axis=1).reshape(2 * nb, c)
    return t_s[idx], np.take_along_axis(values, idx, axis=0)


def error_values(e: NavErrors) -> FloatArray:
    """The nine error columns of ``errors.csv`` (attitude, velocity, position, N/E/D)."""
    return np.concatenate([e.attitude_rad, e.velocity_mps, e.position_m], axis=1)


def keep_errors(e: NavErrors, points: int = MAX_POINTS) -> Kept:
    """The drawn rows of errors held in memory."""
    k = RowKeeper(int(e.t_s.shape[0]), 9, points)
    k.add_errors(e)
    return k.kept()


def read_errors_csv(path: str | Path) -> NavErrors:
    """``errors.csv`` read back (the header of :data:`rins_nav.core.offline.CSV_HEADER`).

    Raises
    ------
    ValueError
        If the file does not have the ten columns of ``errors.csv``.
    """
    from rins_nav.core.offline import CSV_HEADER

    p = Path(path)
    with p.open(encoding="utf-8") as f:
        header = f.readline().strip()
        if header != CSV_HEADER:
            raise ValueError(f"{p}: header {header!r}, expected {CSV_HEADER!r}")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    if data.shape[0] and data.shape[1] != 10:
        raise ValueError(f"{p}: {data.shape[1]} columns, expected 10")
    data = data.reshape(-1, 10)
    return NavErrors(data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10])


class RunRows:
    """What a figure keeps of one navigation as its rows come: errors, open loop, 1-sigma.

    Its methods are the callbacks of :func:`rins_nav.core.offline.run_offline`
    (``on_rows``, ``on_open_loop``, ``on_filter``); a live run feeds :meth:`on_rows`
    with the rows it receives.

    Parameters
    ----------
    expected_rows : int
        Output rows of the run (sets the bins of the :class:`RowKeeper`).
    """

    def __init__(self, expected_rows: int, points: int = MAX_POINTS) -> None:
        self.full = RowKeeper(expected_rows, 9, points)
        self.open_loop = RowKeeper(expected_rows, 9, points)
        self.sigma = RowKeeper(expected_rows, 9, points)

    def on_rows(self, e: NavErrors) -> None:
        """Errors of some output rows."""
        self.full.add_errors(e)

    def on_open_loop(self, e: NavErrors) -> None:
        """Open-loop errors of the same rows."""
        self.open_loop.add_errors(e)

    def on_filter(self, rows: Any) -> None:
        """Output rows with the filter's covariance (``rins_nav.core.stream.Rows``)."""
        cov = getattr(rows, "filter_cov", None)
        if cov is None or not len(rows.t_s):
            return
        d = np.diagonal(np.asarray(cov), axis1=-2, axis2=-1)[:, :9]
        self.sigma.add(rows.t_s, np.sqrt(np.maximum(d, 0.0)))

    def stack(self, label: str, closed_form: Any = None) -> StackErrors:
        """The navigation to draw; ``closed_form(t_s) -> NavErrors | None`` overlays it.

        The closed form is evaluated at the drawn stamps; without one, the open-loop view
        is overlaid when the run computed it.
        """
        full = self.full.kept()
        overlay, kind = None, ""
        if closed_form is not None and full.t_s.shape[0]:
            cf = closed_form(full.t_s.reshape(-1))
            if cf is not None:
                m = full.t_s.shape[0]
                vals = error_values(cf).reshape(m, 9, 9)[:, np.arange(9), np.arange(9)]
                overlay, kind = Kept(full.t_s, vals, full.rows, full.step), "closed form"
        if overlay is None and self.open_loop.rows:
            overlay, kind = self.open_loop.kept(), "open loop"
        sigma = self.sigma.kept() if self.sigma.rows else None
        return StackErrors(label, full, overlay, kind, sigma)


def result_stack(result: Any, label: str, points: int = MAX_POINTS) -> StackErrors:
    """The navigation to draw from a run that kept its rows (``OfflineResult``)."""
    rows = RunRows(result.n_rows, points)
    if result.errors is not None:
        rows.on_rows(result.errors)
    overlay = result.closed_form if result.closed_form is not None else result.open_loop
    kind = "closed form" if result.closed_form is not None else "open loop"
    if result.filter_cov is not None and result.t_s is not None:
        d = np.diagonal(result.filter_cov, axis1=-2, axis2=-1)[:, :9]
        rows.sigma.add(result.t_s, np.sqrt(np.maximum(d, 0.0)))
    st = rows.stack(label)
    if overlay is not None:
        st = StackErrors(label, st.full, keep_errors(overlay, points), kind, st.sigma)
    return st


def describe(scenario: Any) -> str:
    """One line of what a scenario runs: duration, rates, body, Earth, table, IMU, filter."""
    sc = scenario
    w, tt, nv = sc.world, sc.turntable, sc.nav
    body = ("stationary" if w.trajectory == "stationary" else w.trajectory)
    parts = [f"{w.duration_s:g} s at {sc.imu.rate_hz:g} Hz, rows at {nv.output_rate_hz:g} Hz",
             f"{body} at {w.latitude_deg:g} deg N",
             f"Earth rotation {'on' if w.earth_rotation else 'off'}"]
    if tt.scheme == "none":
        parts.append("IMU fixed to the body")
    elif tt.scheme == "continuous":
        parts.append(f"table continuous {tt.rate_dps:g} deg/s about {tt.axis}")
    else:
        parts.append(f"table {tt.scheme} about {tt.axis}")
    if getattr(nv, "filter", "none") != "none":
        parts.append(f"filter {nv.filter}")
    return ", ".join(parts)


def errors_title(verb: str, source: str) -> str:
    """First title line of ``errors.png``."""
    return (f"{verb}: {source}: navigation errors (estimate - truth, NED; attitude, velocity, "
            "position; units per panel)")


# ---------------------------------------------------------------------------------------------
# background import


def import_in_background(module: str) -> threading.Thread:
    """Start importing ``module`` in a daemon thread (while a run goes).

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


class Preload:
    """matplotlib imported and the ``errors.png`` skeleton built in the background.

    A verb makes one as its run starts: the import (about half a second) and the nine
    empty panels (their ticks and fonts drawn once) are done by a daemon thread while the
    navigation kernels run (they release the GIL); :func:`errors_figure` then only draws the
    data. Whatever fails in the thread is raised again by the drawing in the caller's
    thread.
    """

    def __init__(self, errors_skeleton: bool = True) -> None:
        self._skeleton: Any = None
        self._want = errors_skeleton
        self._thread = threading.Thread(target=self._load, name="rins-plot-preload",
                                        daemon=True)
        self._thread.start()

    def _load(self) -> None:
        try:
            st = _style()
            if self._want:
                self._skeleton = _errors_skeleton(st)
        except Exception:  # noqa: S110 - the drawing, in the caller's thread, reports it
            pass

    def take_errors_skeleton(self) -> Any:
        """The skeleton ``(figure, axes)`` (waits for the thread), or None; given once."""
        self._thread.join()
        sk, self._skeleton = self._skeleton, None
        return sk


def preload(errors_skeleton: bool = True) -> Preload:
    """Start importing matplotlib (and building the errors skeleton) in the background."""
    return Preload(errors_skeleton)


def _style() -> Any:
    return importlib.import_module(STYLE_MODULE)


# ---------------------------------------------------------------------------------------------
# errors.png


@dataclass(frozen=True, eq=False)
class StackErrors:
    """One navigation's errors to draw.

    Attributes
    ----------
    label : str
        ``CINS``, ``RINS`` or a stack's name.
    full : Kept
        The errors of the navigation (9 columns).
    overlay : Kept or None
        The closed form or the open-loop view at the same kind of rows (9 columns).
    overlay_kind : str
        ``closed form`` or ``open loop``.
    sigma : Kept or None
        The filter's 1-sigma of psi, dv, dr N/E/D (9 columns, SI).
    """

    label: str
    full: Kept
    overlay: Kept | None = None
    overlay_kind: str = ""
    sigma: Kept | None = None


@dataclass(eq=False)
class Drawn:
    """A figure written.

    Attributes
    ----------
    path : Path
    seconds : float
        Wall time of the drawing, the wait for matplotlib's import included [s].
    figure : matplotlib.figure.Figure
        The figure (closed; its artists keep their data).
    lines : dict
        ``(label, view, column) -> Line2D`` of every series drawn (view ``full``,
        ``overlay`` or ``sigma``; columns as in the CSV, 0-based after ``t_s``).
    scales : dict
        ``column -> (unit, SI value of one unit, log)``: a line's y data is
        ``value / scale`` (``|value| / scale`` on a log axis).
    t_origin_s, t_unit_s : float
        x data is ``(t_s - t_origin_s) / t_unit_s``.
    waited_s : float
        Part of ``seconds`` spent waiting for the background import (:class:`Preload`) or
        importing matplotlib [s].
    note : str
        What was drawn (rows, decimation, axes), also written into the PNG's Description.
    """

    path: Path
    seconds: float
    figure: Any
    lines: dict[tuple[str, str, int], Any] = field(default_factory=dict)
    scales: dict[int, tuple[str, float, bool]] = field(default_factory=dict)
    t_origin_s: float = 0.0
    t_unit_s: float = 1.0
    waited_s: float = 0.0
    note: str = ""


def color_of(label: str, i: int) -> str:
    """The style's colour of CINS and RINS; other labels after them in the tab10 cycle."""
    up = label.upper()
    if "CINS" in up:
        return "tab:blue"
    if "RINS" in up:
        return "tab:red"
    return ("tab:green", "tab:purple", "tab:brown", "tab:olive")[i % 4]


def time_axis(t0: float, t1: float) -> tuple[float, str]:
    """Unit of a time axis spanning ``t1 - t0`` seconds: (seconds per unit, name)."""
    span = t1 - t0
    if span > 4 * 3600.0:
        return 3600.0, "h"
    if span > 900.0:
        return 60.0, "min"
    return 1.0, "s"


def _peak(v: FloatArray) -> float:
    a = np.abs(v[np.isfinite(v)])
    return float(a.max()) if a.size else 0.0


def _ticks(ax: Any, log: bool, ticker: Any) -> None:
    """Few ticks, plain labels (no mathtext: tick text is what a figure's time goes to)."""
    ax.xaxis.set_major_locator(ticker.MaxNLocator(6))
    ax.xaxis.set_minor_locator(ticker.NullLocator())
    if log:
        ax.yaxis.set_major_locator(ticker.LogLocator(numticks=5))
        ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _p: f"{v:g}"))
    else:
        ax.yaxis.set_major_locator(ticker.MaxNLocator(5))
        ax.yaxis.set_major_formatter(ticker.ScalarFormatter(useOffset=False))
    ax.yaxis.set_minor_locator(ticker.NullLocator())
    ax.tick_params(labelsize=7, pad=2)


def _rows_note(stacks: Sequence[StackErrors]) -> str:
    parts = []
    for s in stacks:
        k = s.full
        if k.decimated:
            parts.append(f"{s.label} {k.rows} rows, drawn as min and max of every {k.step} "
                         f"({k.t_s.shape[0]} points)")
        else:
            parts.append(f"{s.label} {k.rows} rows, all drawn")
    return "; ".join(parts)


def _errors_skeleton(st: Any) -> tuple[Any, Any]:
    """The nine empty panels of ``errors.png``, drawn once (ticks made, glyphs cached)."""
    from matplotlib import ticker
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGSIZE, dpi=st.DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 3, sharex=True)
    for ax in axes.flat:
        _ticks(ax, False, ticker)
        ax.grid(True, alpha=0.3)
        ax.set_ylabel("0123456789 -.,()[]/", fontsize=8)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.91, bottom=0.115, hspace=0.12,
                        wspace=0.3)
    fig.canvas.draw()
    return fig, axes


FIGSIZE = (12.8, 8.6)
"""Size of ``errors.png`` [in] (at the style's DPI)."""


def errors_figure(stacks: Sequence[StackErrors], path: str | Path, *, title: str,
                  subtitle: str = "", preloaded: Preload | None = None) -> Drawn:
    """Draw ``errors.png``: the errors over time, one panel per quantity and axis.

    Rows: attitude, velocity, position; columns: N, E, D. Each navigation in its colour
    (CINS blue, RINS red); where the run computes it, the closed form dashed in the
    navigation's darker colour, or the open-loop view as a thin line over the thick
    translucent full-mechanization line (the report's style); the filter's 1-sigma as a
    band about zero. Each panel's unit makes its largest value read between about 0.5
    and 500; a panel whose series' peaks differ by more than :data:`LOG_RATIO` shows
    ``|error|`` on a log axis (stated on the axis and in the note), the others are linear.

    Parameters
    ----------
    stacks : sequence of StackErrors
        One or more navigations (e.g. CINS and RINS).
    path : str or Path
        PNG to write (its folder is created).
    title : str
        First title line (e.g. the scenario and the units).
    subtitle : str
        Second title line.
    preloaded : Preload, optional
        The skeleton built in the background while the run went (:func:`preload`).

    Returns
    -------
    Drawn
    """
    t_start = time.perf_counter()
    sk = preloaded.take_errors_skeleton() if preloaded is not None else None
    st = _style()
    from matplotlib import ticker

    waited = time.perf_counter() - t_start

    fig, axes = sk if sk is not None else _errors_skeleton(st)
    path = Path(path)
    live = [s for s in stacks if s.full.t_s.shape[0]]
    t0 = min((float(np.nanmin(s.full.t_s)) for s in live), default=0.0)
    t1 = max((float(np.nanmax(s.full.t_s)) for s in live), default=1.0)
    tdiv, tname = time_axis(t0, t1)
    drawn = Drawn(path, 0.0, fig, t_origin_s=t0, t_unit_s=tdiv, waited_s=waited)
    logs = []
    with_overlay = any(s.overlay is not None for s in live)
    for qi, q in enumerate(QUANTITIES):
        for ci, ch in enumerate(CHANNELS):
            col = 3 * qi + ci
            ax = axes[qi, ci]
            peaks = [p for p in (_peak(s.full.values[:, col]) for s in live) if p > 0.0]
            log = len(peaks) >= 2 and max(peaks) > LOG_RATIO * min(peaks)
            big = max([0.0, *peaks]
                      + [_peak(k.values[:, col]) for s in live for k in (s.overlay, s.sigma)
                         if k is not None and k.t_s.shape[0]])
            unit, scale = st.display_unit(q, big)
            drawn.scales[col] = (unit, scale, log)
            for i, s in enumerate(live):
                _draw_stack(ax, s, i, col, log, scale, t0, tdiv, with_overlay, st, drawn)
            if log:
                ax.set_yscale("log")
                _ticks(ax, True, ticker)
                logs.append(f"{q} {ch}")
            else:
                ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
            label = st.quantity_label(q, ch)
            ax.set_ylabel(f"|{label}| [{unit}], log" if log else f"{label} [{unit}]",
                          fontsize=8)
            if qi == 2:
                ax.set_xlabel(f"time since {t0:g} s [{tname}]" if t0 else f"time [{tname}]",
                              fontsize=8)
    handles, labels = [], []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=min(6, max(1, len(labels))),
               fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.028))
    axes_note = ("y linear" if not logs else
                 f"log |error| where the peaks differ more than {LOG_RATIO:g} x ("
                 + ", ".join(logs) + "), linear elsewhere")
    drawn.note = f"{_rows_note(live)}; {axes_note}"
    fig.text(0.5, 0.005, drawn.note, ha="center", va="bottom", fontsize=7, color="0.35")
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    if not subtitle:
        fig.subplots_adjust(top=0.94)
    _write(st, fig, path, title, drawn.note)
    drawn.seconds = time.perf_counter() - t_start
    return drawn


_DARK = {"tab:blue": "navy", "tab:red": "darkred"}


def _draw_stack(ax: Any, s: StackErrors, i: int, col: int, log: bool, scale: float,
                t0: float, tdiv: float, with_overlay: bool, st: Any, drawn: Drawn) -> None:
    """One navigation's lines in one panel (:func:`errors_figure`)."""
    color = color_of(s.label, i)
    if s.sigma is not None and s.sigma.t_s.shape[0]:
        ts, sv = s.sigma.column(col)
        x = (ts - t0) / tdiv
        if log:
            (art,) = ax.plot(x, sv / scale, color=color, lw=0.8, ls=":",
                             label=f"{s.label} filter 1-sigma")
        else:
            art = ax.fill_between(x, -sv / scale, sv / scale, color=color, alpha=0.15, lw=0,
                                  label=f"{s.label} filter 1-sigma")
        drawn.lines[(s.label, "sigma", col)] = art
    ts, v = s.full.column(col)
    y = np.abs(v) / scale if log else v / scale
    full_style = {"lw": 2.4, "alpha": st.FULL_ALPHA} if with_overlay else {"lw": 1.2}
    (ln,) = ax.plot((ts - t0) / tdiv, y, color=color, label=s.label, **full_style)
    drawn.lines[(s.label, "full", col)] = ln
    if s.overlay is not None and s.overlay.t_s.shape[0]:
        ts, v = s.overlay.column(col)
        y = np.abs(v) / scale if log else v / scale
        kind = s.overlay_kind or "overlay"
        if kind == "closed form":
            (ln,) = ax.plot((ts - t0) / tdiv, y, color=_DARK.get(color, "black"),
                            ls=st.CLOSED_STYLE["linestyle"], lw=st.CLOSED_STYLE["linewidth"],
                            label=f"{s.label} closed form [derived]")
        else:
            (ln,) = ax.plot((ts - t0) / tdiv, y, color=color, lw=0.9,
                            label=f"{s.label} {kind}")
        drawn.lines[(s.label, "overlay", col)] = ln


def _write(st: Any, fig: Any, path: Path, title: str, note: str) -> None:
    import rins_nav

    st.save(fig, path, metadata={"Title": title, "Description": note,
                                 "Software": f"rins {rins_nav.__version__}"},
            pil_kwargs={"compress_level": 1})  # zlib's fastest: 3 x faster, 10 % larger


# ---------------------------------------------------------------------------------------------
# solution.png


@dataclass(frozen=True, eq=False)
class Solution:
    """A navigation solution over time (the columns of a ``solution.csv``).

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Stamps [s].
    lat_rad, lon_rad, h_m : ndarray, shape (n,)
        Geodetic position [rad, rad, m].
    v_ned_mps : ndarray, shape (n, 3)
        Velocity, NED [m/s].
    rpy_rad : ndarray, shape (n, 3)
        Roll, pitch, yaw of ``C_nb`` [rad].
    sigma : ndarray, shape (n, 9), or None
        The filter's 1-sigma of psi N/E/D [rad], dv N/E/D [m/s], dr N/E/D [m].
    """

    t_s: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    v_ned_mps: FloatArray
    rpy_rad: FloatArray
    sigma: FloatArray | None = None


def local_east_north(lat_rad: FloatArray, lon_rad: FloatArray,
                     h_m: FloatArray) -> tuple[FloatArray, FloatArray]:
    """East and north of each position from the first one [m] (the local level at the start)."""
    from rins_sim.world import earth

    lat = np.asarray(lat_rad, dtype=float)
    lon = np.asarray(lon_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    ned = earth.ned_offset_m(np.full_like(lat, lat[0]), np.full_like(lon, lon[0]),
                             np.full_like(h, h[0]), lat, lon, h)
    return ned[..., 1], ned[..., 0]


def _wrap_breaks(x: FloatArray, y_deg: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Break a wrapped angle's line where it jumps by more than 180 deg (a NaN between)."""
    jump = np.nonzero(np.abs(np.diff(y_deg)) > 180.0)[0]
    if not jump.size:
        return x, y_deg
    return np.insert(x, jump + 1, np.nan), np.insert(y_deg, jump + 1, np.nan)


def solution_figure(sol: Solution, path: str | Path, *, title: str, subtitle: str = "",
                    errors: StackErrors | None = None, points: int = MAX_POINTS) -> Drawn:
    """Draw ``solution.png``: a run without truth, and its errors against a reference.

    Left, the track on a local east-north map (from the first position; start and end
    marked); middle, roll/pitch/yaw, NED velocity and height over time; right, with
    ``errors`` (a reference in the bag) the attitude, velocity and position errors N/E/D
    with the filter's 1-sigma band about zero, else, where a filter runs, its 1-sigma
    of attitude, velocity and position on log axes.

    Parameters
    ----------
    sol : Solution
    path : str or Path
    title, subtitle : str
    errors : StackErrors, optional
        The errors against a reference (its ``sigma`` drawn as bands).
    points : int
        Rows drawn at most per series (:class:`RowKeeper`).

    Returns
    -------
    Drawn
        ``lines`` keyed ``("solution", name, i)`` for the middle panels (``rpy``, ``v``,
        ``h``), ``("track", "en", 0)``, and as :func:`errors_figure` for the errors.
    """
    t_start = time.perf_counter()
    st = _style()
    from matplotlib import ticker
    from matplotlib.figure import Figure

    path = Path(path)
    t = np.asarray(sol.t_s, dtype=float)
    n = t.shape[0]
    east, north = local_east_north(sol.lat_rad, sol.lon_rad, sol.h_m) if n else (t, t)
    t0 = float(t[0]) if n else 0.0
    tdiv, tname = time_axis(t0, float(t[-1]) if n else 1.0)
    cols = np.concatenate([np.rad2deg(sol.rpy_rad), sol.v_ned_mps, np.asarray(sol.h_m)[:, None]],
                          axis=1) if n else np.empty((0, 7))
    keep = RowKeeper(n, 7, points)
    keep.add(t, cols)
    k = keep.kept()
    third = errors is not None or sol.sigma is not None
    fig = Figure(figsize=(14.5 if third else 11.0, 8.2), dpi=st.DPI)
    gs = fig.add_gridspec(3, 3 if third else 2, width_ratios=[1.25, 1, 1] if third
                          else [1.25, 1])
    drawn = Drawn(path, 0.0, fig, t_origin_s=t0, t_unit_s=tdiv)
    # the track
    ax = fig.add_subplot(gs[:, 0])
    stride = max(1, math.ceil(n / points))
    sel = np.union1d(np.arange(0, n, stride), [n - 1]) if n else np.arange(0)
    big = max(_peak(east), _peak(north))
    unit, scale = st.display_unit("position", big)
    (ln,) = ax.plot(east[sel] / scale, north[sel] / scale, color="0.2", lw=1.0, label="track")
    drawn.lines[("track", "en", 0)] = ln
    drawn.scales[-1] = (unit, scale, False)
    if n:
        ax.plot(east[0] / scale, north[0] / scale, "o", color="tab:green", ms=7, label="start")
        ax.plot(east[-1] / scale, north[-1] / scale, "s", color="tab:red", ms=7, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"east [{unit}]", fontsize=8)
    ax.set_ylabel(f"north [{unit}]", fontsize=8)
    ax.set_title("track from the first position (local level)", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    _ticks(ax, False, ticker)
    ax.xaxis.set_major_locator(ticker.MaxNLocator(5))
    colors = ("tab:blue", "tab:orange", "tab:green")
    mids = (("rpy", ("roll", "pitch", "yaw"), "attitude [deg]", (0, 1, 2)),
            ("v", ("N", "E", "D"), "velocity NED [m/s]", (3, 4, 5)),
            ("h", ("height",), "height [m]", (6,)))
    for r, (key, names, ylabel, idx) in enumerate(mids):
        ax = fig.add_subplot(gs[r, 1])
        for j, (name, c) in enumerate(zip(names, idx, strict=True)):
            ts, v = k.column(c)
            x = (ts - t0) / tdiv
            if key == "rpy" and name == "yaw":
                x, v = _wrap_breaks(x, v)
            (ln,) = ax.plot(x, v, color=colors[j], lw=1.0, label=name)
            drawn.lines[("solution", key, j)] = ln
        ax.set_ylabel(ylabel, fontsize=8)
        ax.legend(fontsize=7, loc="best", ncol=3)
        ax.grid(True, alpha=0.3)
        _ticks(ax, False, ticker)
        if r == 2:
            ax.set_xlabel(f"time since {t0:g} s [{tname}]", fontsize=8)
    notes = [f"{n} rows" + (f", drawn as min and max of every {k.step}" if k.decimated
                            else ", all drawn")]
    if errors is not None:
        _error_column(fig, gs, errors, st, ticker, drawn, t0, tdiv, tname)
        notes.append("errors against the reference: " + _rows_note([errors]))
    elif sol.sigma is not None:
        skeep = RowKeeper(n, 9, points)
        skeep.add(t, np.asarray(sol.sigma, dtype=float))
        sk = skeep.kept()
        for qi, q in enumerate(QUANTITIES):
            ax = fig.add_subplot(gs[qi, 2])
            cols_q = range(3 * qi, 3 * qi + 3)
            big = max(_peak(sk.values[:, c]) for c in cols_q)
            unit, scale = st.display_unit(q, big)
            for j, c in enumerate(cols_q):
                ts, v = sk.column(c)
                pos = v > 0.0
                (ln,) = ax.plot((ts[pos] - t0) / tdiv, v[pos] / scale, color=colors[j],
                                lw=1.0, label=CHANNELS[j])
                drawn.lines[("sigma", q, j)] = ln
            ax.set_yscale("log")
            ax.set_ylabel(f"filter 1-sigma {q} [{unit}], log", fontsize=8)
            ax.legend(fontsize=7, loc="best", ncol=3)
            ax.grid(True, alpha=0.3)
            _ticks(ax, True, ticker)
            if qi == 2:
                ax.set_xlabel(f"time since {t0:g} s [{tname}]", fontsize=8)
        notes.append("filter 1-sigma on log axes")
    drawn.note = "; ".join(notes)
    fig.text(0.5, 0.005, drawn.note, ha="center", va="bottom", fontsize=7, color="0.35")
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.9 if subtitle else 0.93, bottom=0.08,
                        hspace=0.18, wspace=0.28)
    _write(st, fig, path, title, drawn.note)
    drawn.seconds = time.perf_counter() - t_start
    return drawn


def _error_column(fig: Any, gs: Any, s: StackErrors, st: Any, ticker: Any, drawn: Drawn,
                  t0: float, tdiv: float, tname: str) -> None:
    """The right column of :func:`solution_figure`: errors N/E/D per quantity, 1-sigma bands."""
    colors = ("tab:blue", "tab:orange", "tab:green")
    for qi, q in enumerate(QUANTITIES):
        ax = fig.add_subplot(gs[qi, 2])
        cols_q = range(3 * qi, 3 * qi + 3)
        big = max([_peak(s.full.values[:, c]) for c in cols_q]
                  + ([_peak(s.sigma.values[:, c]) for c in cols_q] if s.sigma is not None
                     else []))
        unit, scale = st.display_unit(q, big)
        for j, c in enumerate(cols_q):
            drawn.scales[c] = (unit, scale, False)
            if s.sigma is not None:
                ts, sv = s.sigma.column(c)
                band = ax.fill_between((ts - t0) / tdiv, -sv / scale, sv / scale,
                                       color=colors[j], alpha=0.12, lw=0)
                drawn.lines[(s.label, "sigma", c)] = band
            ts, v = s.full.column(c)
            (ln,) = ax.plot((ts - t0) / tdiv, v / scale, color=colors[j], lw=1.0,
                            label=CHANNELS[j])
            drawn.lines[(s.label, "full", c)] = ln
        ax.axhline(0.0, color="0.7", lw=0.6, zorder=0)
        ax.set_ylabel(f"{q} error [{unit}]" + (", 1-sigma band" if s.sigma is not None
                                                else ""), fontsize=8)
        ax.set_title(f"against the reference: {q}" if qi == 0 else "", fontsize=9)
        ax.legend(fontsize=7, loc="best", ncol=3)
        ax.grid(True, alpha=0.3)
        _ticks(ax, False, ticker)
        if qi == 2:
            ax.set_xlabel(f"time since {t0:g} s [{tname}]", fontsize=8)
