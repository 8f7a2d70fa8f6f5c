"""The rows of a run kept for its picture: CSV-shaped arrays in bounded memory.

The figures of :mod:`rins_nav.report.run_plots` draw from the columns of ``errors.csv``
(:class:`rins_nav.core.nav_errors.NavErrors`: ``t_s``, attitude, velocity, position, N/E/D
each) and of a solution (:class:`Solution`), reduced by a :class:`RowKeeper`: every row up
to :data:`MAX_POINTS`, beyond that the smallest and the largest value of each column in every
bin of consecutive rows (each drawn point is a row of the CSV; peaks and the envelope of an
oscillation survive; the figure says so). A keeper is fed as the rows are computed or
received (:class:`RunRows` has the callbacks of :func:`rins_nav.core.offline.run_offline`),
so memory does not grow with the run. numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rins_nav.core.nav_errors import NavErrors

FloatArray = NDArray[np.float64]

MAX_POINTS = 1000
"""Rows drawn per series at most; a longer series is drawn as min/max per bin (500 bins
over a panel about 340 pixels wide: more than one per pixel)."""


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


def keep_rows(t_s: FloatArray, values: FloatArray, points: int = MAX_POINTS) -> Kept:
    """The drawn rows of any columns held in memory, shape (n,) and (n, c)."""
    v = np.asarray(values, dtype=float)
    k = RowKeeper(int(v.shape[0]), v.shape[1], points)
    k.add(t_s, v)
    return k.kept()


def _numbers(f: Any, columns: int) -> FloatArray:
    """The rows after a CSV's header, shape (n, columns) (n = 0 for none).

    Raises
    ------
    ValueError
        For a row of another width.
    """
    text = f.read()
    if not text.strip():
        return np.empty((0, columns))
    d = np.loadtxt(text.splitlines(), delimiter=",", ndmin=2)
    if d.shape[1] != columns:
        raise ValueError(f"{getattr(f, 'name', 'CSV')}: {d.shape[1]} columns, expected "
                         f"{columns}")
    return d


def read_solution_csv(path: str | Path) -> Solution:
    """A recording's ``solution.csv`` (:mod:`rins_nav.bag.recording`) as a :class:`Solution`.

    Degrees become radians; the filter's sigmas (when written) are put in the order of
    :attr:`Solution.sigma`.

    Raises
    ------
    ValueError
        If the header is not that of ``solution.csv``.
    """
    from rins_nav.bag.recording import SIGMA_COLUMNS, SOLUTION_COLUMNS

    p = Path(path)
    with p.open(encoding="utf-8") as f:
        header = tuple(f.readline().strip().split(","))
        sig = header == SOLUTION_COLUMNS + SIGMA_COLUMNS
        if header != SOLUTION_COLUMNS and not sig:
            raise ValueError(f"{p}: header {','.join(header)!r}, expected "
                             f"{','.join(SOLUTION_COLUMNS)!r} (and the sigmas)")
        d = _numbers(f, len(header))
    sigma = None
    if sig:  # (n, e, d [m], vn, ve, vd [m/s], roll, pitch, yaw [deg]) -> attitude first
        s = d[:, 10:19]
        sigma = np.concatenate([np.deg2rad(s[:, 6:9]), s[:, 3:6], s[:, 0:3]], axis=1)
    return Solution(d[:, 0], np.deg2rad(d[:, 1]), np.deg2rad(d[:, 2]), d[:, 3], d[:, 4:7],
                    np.deg2rad(d[:, 7:10]), sigma)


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
        data = _numbers(f, 10)
    return NavErrors(data[:, 0], data[:, 1:4], data[:, 4:7], data[:, 7:10])


def expected_rows(scenario: Any) -> int:
    """About how many output rows a scenario makes (``duration x output rate + 2``).

    What a :class:`RowKeeper` is sized with, without building the rows' indices (a run of a
    million seconds would build ten million of them).
    """
    return int(math.floor(float(scenario.world.duration_s)
                          * float(scenario.nav.output_rate_hz))) + 2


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
        is overlaid when the run computed it. Neither with a filter (:attr:`sigma` rows):
        both are free-inertial views, which the filter's corrections leave behind.
        """
        full = self.full.kept()
        overlay, kind = None, ""
        if self.sigma.rows:
            return StackErrors(label, full, None, "", self.sigma.kept())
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
    if overlay is not None and st.sigma is None:  # free-inertial views: not with a filter
        st = StackErrors(label, st.full, keep_errors(overlay, points), kind, st.sigma)
    return st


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
        The filter's 1-sigma of the attitude (roll, pitch, yaw, or the tilt N/E/D) [rad],
        the velocity N/E/D [m/s] and the position N/E/D [m].
    """

    t_s: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    v_ned_mps: FloatArray
    rpy_rad: FloatArray
    sigma: FloatArray | None = None
