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

Both draw CSV-shaped arrays kept by :mod:`rins_nav.report.run_rows` (decimated for drawing
as the figure states). This module imports numpy only; matplotlib
(:mod:`rins_nav.report.style`, about half a second to import) is imported when a figure is
drawn, and a verb has that done in a helper process while its run goes
(:mod:`rins_nav.report.plotter`).
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Collection, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rins_nav.report.run_rows import MAX_POINTS, Kept, RowKeeper, Solution, StackErrors

FloatArray = NDArray[np.float64]

ERRORS_FIGURE = "errors.png"
SOLUTION_FIGURE = "solution.png"
LOG_RATIO = 30.0
"""A panel draws ``|error|`` on a log axis where the peaks of its series differ by more."""
QUANTITIES = ("attitude", "velocity", "position")
CHANNELS = ("N", "E", "D")
STYLE_MODULE = "rins_nav.report.style"


def style() -> Any:
    """:mod:`rins_nav.report.style` (imports matplotlib the first time)."""
    return importlib.import_module(STYLE_MODULE)


# ---------------------------------------------------------------------------------------------
# errors.png


@dataclass(eq=False)
class Drawn:
    """A figure written.

    Attributes
    ----------
    path : Path
    seconds : float
        Wall time of the drawing [s] (as the verb waited for it: the wait for the import
        included, :attr:`waited_s`).
    figure : matplotlib.figure.Figure or None
        The figure (closed; its artists keep their data); None when a helper process drew
        it (:class:`rins_nav.report.plotter.Plotter`).
    lines : dict
        ``(label, view, column) -> (x, y)``: the data of every series as the figure's
        artists hold it, read off them after drawing (view ``full``, ``overlay`` or
        ``sigma``; columns as in the CSV, 0-based after ``t_s``; a band's outline).
    scales : dict
        ``column -> (unit, SI value of one unit, log)``: a line's y data is
        ``value / scale`` (``|value| / scale`` on a log axis).
    t_origin_s, t_unit_s : float
        x data is ``(t_s - t_origin_s) / t_unit_s``.
    waited_s : float
        Part of ``seconds`` spent waiting for matplotlib's import and the skeleton [s].
    note : str
        What was drawn (rows, decimation, axes), also written into the PNG's Description.
    rgba : ndarray or None
        The rendered image, shape (height, width, 4), when drawn ``to_buffer``.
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
    rgba: Any = None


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


def cost_line(drawn: Drawn, run_s: float) -> str:
    """The verb's line naming the figure and what it cost beside the run it shows."""
    wait = (f", {drawn.waited_s:.2f} s of it for matplotlib's import"
            if drawn.waited_s >= 0.005 else "")
    share = 100.0 * drawn.seconds / run_s if run_s > 0.0 else math.inf
    return (f"wrote {drawn.path} in {drawn.seconds:.2f} s{wait} ({share:.0f} % of the "
            f"{run_s:.2f} s before it; {drawn.note})")


def color_of(label: str, i: int) -> str:
    """The style's colour of CINS and RINS; other labels after them in the tab10 cycle."""
    up = label.upper()
    if "CINS" in up:
        return "tab:blue"
    if "RINS" in up:
        return "tab:red"
    return ("tab:green", "tab:purple", "tab:brown", "tab:olive")[i % 4]


def time_label(t0: float, unit: str) -> str:
    """The x label of a time axis starting at ``t0`` [s]."""
    return f"time since {t0:g} s [{unit}]" if t0 else f"time [{unit}]"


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


def errors_skeleton() -> tuple[Any, Any]:
    """The nine empty panels of ``errors.png``, drawn once: ``(figure, axes (3, 3))``.

    The ticks are made and the glyphs cached by that first draw, so that
    :func:`errors_figure` given the skeleton draws the data only (a helper process builds
    it while the run goes).
    """
    st = style()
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
        # the labels at fixed places (not moved past the tick labels at each draw), and the
        # ticks of any limits made now
        ax.yaxis.set_label_coords(-0.15, 0.5)
        ax.xaxis.set_label_coords(0.5, -0.13)
        ax.xaxis.get_major_ticks(10)
        ax.yaxis.get_major_ticks(10)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.91, bottom=0.115, hspace=0.12,
                        wspace=0.3)
    fig.canvas.draw()
    return fig, axes


FIGSIZE = (12.8, 8.6)
"""Size of ``errors.png`` [in] (at the style's DPI)."""


def errors_figure(stacks: Sequence[StackErrors], path: str | Path, *, title: str,
                  subtitle: str = "", skeleton: tuple[Any, Any] | None = None,
                  panels: Collection[int] | None = None, decorations: bool = True,
                  to_buffer: bool = False) -> Drawn:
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
    skeleton : (figure, axes), optional
        :func:`errors_skeleton`, built beforehand (used once).
    panels : collection of int, optional
        Draw only these panels (``3 * quantity + axis``), the others left blank; default
        all (two processes draw a figure in two parts: :mod:`rins_nav.report.plotter`).
    decorations : bool
        Draw the title, the legend and the note.
    to_buffer : bool
        Render into :attr:`Drawn.rgba` instead of writing ``path``.

    Returns
    -------
    Drawn
    """
    t_start = time.perf_counter()
    st = style()
    from matplotlib import ticker

    fig, axes = skeleton if skeleton is not None else errors_skeleton()
    path = Path(path)
    chosen = set(range(9)) if panels is None else set(panels)
    live = [finite(s) for s in stacks if s.full.t_s.shape[0]]
    t0 = min((float(np.nanmin(s.full.t_s)) for s in live), default=0.0)
    t1 = max((float(np.nanmax(s.full.t_s)) for s in live), default=1.0)
    tdiv, tname = time_axis(t0, t1)
    drawn = Drawn(path, 0.0, fig, t_origin_s=t0, t_unit_s=tdiv)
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
            if log:
                logs.append(f"{q} {ch}")
            if col not in chosen:
                ax.set_visible(False)
                continue
            for i, s in enumerate(live):
                _draw_stack(ax, s, i, col, log, scale, t0, tdiv, with_overlay, st, drawn)
            if log:
                ax.set_yscale("log")
                _ticks(ax, True, ticker)
            else:  # the zero line (axhline would autoscale the panel once more)
                ax.plot((0.0, 1.0), (0.0, 0.0), transform=ax.get_yaxis_transform(),
                        color="0.7", lw=0.6, zorder=0)
            label = st.quantity_label(q, ch)
            ax.set_ylabel(f"|{label}| [{unit}], log" if log else f"{label} [{unit}]",
                          fontsize=8)
            if qi == 2:
                ax.set_xlabel(time_label(t0, tname), fontsize=8)
    axes_note = ("y linear" if not logs else
                 f"log |error| where the peaks differ more than {LOG_RATIO:g} x ("
                 + ", ".join(logs) + "), linear elsewhere")
    drawn.note = f"{_rows_note(live)}; {axes_note}"
    lines = _wrapped(title, subtitle)
    if decorations:
        handles, labels = [], []
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                if lab not in labels:
                    handles.append(h)
                    labels.append(lab)
        fig.legend(handles, labels, loc="lower center", ncol=min(6, max(1, len(labels))),
                   fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.028))
        fig.text(0.5, 0.005, drawn.note, ha="center", va="bottom", fontsize=7, color="0.35")
        fig.suptitle("\n".join(lines), fontsize=10)
    fig.subplots_adjust(top=0.97 - 0.03 * len(lines))
    if to_buffer:
        fig.canvas.draw()
        drawn.rgba = np.array(fig.canvas.buffer_rgba())
        drawn.lines = {k: _artist_data(a) for k, a in drawn.lines.items()}
    else:
        _write(st, drawn, title)
    drawn.seconds = time.perf_counter() - t_start
    return drawn


TITLE_CHARS = 150
"""Title lines longer than this are wrapped."""


def _wrapped(title: str, subtitle: str) -> list[str]:
    import textwrap

    out: list[str] = []
    for text in (title, subtitle):
        if text:
            out += textwrap.wrap(text, TITLE_CHARS, break_on_hyphens=False) or [""]
    return out


def finite(s: StackErrors) -> StackErrors:
    """The navigation with every non-finite value (a diverged run) drawn as a gap (NaN)."""
    def clean(k: Kept | None) -> Kept | None:
        if k is None or np.all(np.isfinite(k.values)):
            return k
        return Kept(k.t_s, np.where(np.isfinite(k.values), k.values, np.nan), k.rows, k.step)

    return StackErrors(s.label, clean(s.full) or s.full, clean(s.overlay), s.overlay_kind,
                       clean(s.sigma))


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
    # the first navigation a little wider, so that the second on top of it leaves it seen
    full_style = ({"lw": 2.4, "alpha": st.FULL_ALPHA} if with_overlay
                  else {"lw": 1.8 if i == 0 else 1.1})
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


def png_metadata(title: str, note: str) -> dict[str, str]:
    """The PNG text chunks of a run's figure: its title, what was drawn, the writer."""
    import rins_nav

    return {"Title": title, "Description": note, "Software": f"rins {rins_nav.__version__}"}


PNG_OPTIONS = {"compress_level": 1}
"""zlib's fastest level: three times faster than the default, files 10 % larger."""


def _write(st: Any, drawn: Drawn, title: str) -> None:
    """Write the PNG (title and note in its metadata); the series read off the artists."""
    st.save(drawn.figure, drawn.path, metadata=png_metadata(title, drawn.note),
            pil_kwargs=PNG_OPTIONS)
    drawn.lines = {k: _artist_data(a) for k, a in drawn.lines.items()}


def _artist_data(artist: Any) -> tuple[FloatArray, FloatArray]:
    """``(x, y)`` of a line as it holds them, or of a band's outline."""
    if hasattr(artist, "get_xdata"):
        return (np.asarray(artist.get_xdata(), dtype=float),
                np.asarray(artist.get_ydata(), dtype=float))
    paths = artist.get_paths()
    v = paths[0].vertices if paths else np.empty((0, 2))
    return np.asarray(v[:, 0], dtype=float), np.asarray(v[:, 1], dtype=float)


# ---------------------------------------------------------------------------------------------
# solution.png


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
    st = style()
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
            ax.set_xlabel(time_label(t0, tname), fontsize=8)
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
                name = ("roll", "pitch", "yaw")[j] if q == "attitude" else CHANNELS[j]
                (ln,) = ax.plot((ts[pos] - t0) / tdiv, v[pos] / scale, color=colors[j],
                                lw=1.0, label=name)
                drawn.lines[("sigma", q, j)] = ln
            ax.set_yscale("log")
            ax.set_ylabel(f"filter 1-sigma {q} [{unit}], log", fontsize=8)
            ax.legend(fontsize=7, loc="best", ncol=3)
            ax.grid(True, alpha=0.3)
            _ticks(ax, True, ticker)
            if qi == 2:
                ax.set_xlabel(time_label(t0, tname), fontsize=8)
        notes.append("filter 1-sigma on log axes")
    drawn.note = "; ".join(notes)
    fig.text(0.5, 0.005, drawn.note, ha="center", va="bottom", fontsize=7, color="0.35")
    lines = _wrapped(title, subtitle)
    fig.suptitle("\n".join(lines), fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.96 - 0.03 * len(lines), bottom=0.08,
                        hspace=0.18, wspace=0.28)
    _write(st, drawn, title)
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
            ax.set_xlabel(time_label(t0, tname), fontsize=8)
