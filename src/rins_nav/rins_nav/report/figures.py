"""The report's figures (the style of :mod:`rins_nav.report.style`).

* :func:`paper_figure`: one of the paper's figures 2-10, each channel's error over time,
  CINS beside RINS, the open-loop view, the full mechanization and the closed form;
* :func:`sweep_figure`: the table-rate sweep on the MEMS preset;
* :func:`schemes_figure`: the rotation schemes side by side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib.ticker
import numpy as np
from numpy.typing import NDArray

from rins_nav.report.cases import Run
from rins_nav.report.effects import Effect
from rins_nav.report.paper_tables import CHANNELS, SOURCES, Figure
from rins_nav.report.style import (
    CINS_COLOR,
    CLOSED_STYLE,
    DPI,
    FULL_ALPHA,
    RINS_COLOR,
    display_unit,
    plt,
    quantity_label,
    save,
)

FloatArray = NDArray[np.float64]


def _largest(*arrays: FloatArray | None) -> float:
    vals = [float(np.max(np.abs(a))) for a in arrays if a is not None and a.size]
    return max(vals) if vals else 0.0


def _effect_text(label: str, eff: Effect | None) -> str:
    if eff is None:
        return ""
    ratio = "" if not math.isfinite(eff.ratio) else f", RINS/CINS = {eff.ratio:.2g}"
    return f"{label}: {eff.classification}{ratio}"


def paper_figure(fig_info: Figure, cins: Run, rins: Run, path: Path,
                 effects_by_view: Mapping[str, Mapping[str, Effect]] | None = None,
                 subtitle: str = "") -> Path:
    """Draw one of the paper's figures 2-10 from a CINS and a RINS run.

    Parameters
    ----------
    fig_info : Figure
        Which figure (source, quantity, caption).
    cins, rins : Run
        The runs of that error source.
    path : Path
        PNG to write.
    effects_by_view : mapping, optional
        ``view -> channel -> Effect``: written into each RINS panel.
    subtitle : str
        Second title line (e.g. the Earth model and the table rate).

    Returns
    -------
    Path
    """
    q = fig_info.quantity
    t = rins.t
    minutes = t[-1] > 900.0
    tx = t / 60.0 if minutes else t
    big = _largest(*(r.open_loop.get(q) for r in (cins, rins)),
                   *(r.full.get(q) for r in (cins, rins)))
    unit, scale = display_unit(q, big)
    fig, axes = plt.subplots(3, 2, figsize=(11.5, 9.4), sharex=True, dpi=DPI)
    systems = ((cins, "CINS", "CINS (IMU fixed)", CINS_COLOR),
               (rins, "RINS", "RINS (IMU rotating about x = N)", RINS_COLOR))
    for col, (run, short, name, color) in enumerate(systems):
        for row, ch in enumerate(CHANNELS):
            ax = axes[row, col]
            i = row
            if run.full:
                ax.plot(tx, run.full[q][:, i] / scale, color=color, alpha=FULL_ALPHA,
                        linewidth=2.6, label=f"{short}: simulation, full mechanization")
            if run.open_loop:
                ax.plot(tx, run.open_loop[q][:, i] / scale, color=color, linewidth=1.1,
                        label=f"{short}: simulation, open-loop (paper's view)")
            if run.closed is not None:
                ax.plot(tx, run.closed[q][:, i] / scale, label="closed form [derived]",
                        **CLOSED_STYLE)
            ax.axhline(0.0, color="0.7", linewidth=0.6, zorder=0)
            ax.grid(True, alpha=0.3)
            ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
            ax.set_ylabel(f"{quantity_label(q, ch)} [{unit}]", fontsize=9)
            ax.set_title(name, loc="left", color=color, fontsize=9.5, fontweight="bold")
            if row == 2:
                ax.set_xlabel("time [min]" if minutes else "time [s]")
            if col == 1 and effects_by_view:
                lines = [_effect_text(v, effects_by_view[v].get(ch)) for v in effects_by_view]
                ax.set_title("\n".join(x for x in lines if x), loc="right", fontsize=7.5)
    handles, labels = [], []
    for ax in (axes[0, 0], axes[0, 1]):
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8.5, frameon=False)
    title = f"Fig. {fig_info.number}: {fig_info.caption}"
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 0.97 if not subtitle else 0.95))
    save(fig, path)
    return path


def horizontal(e: FloatArray) -> FloatArray:
    """Horizontal norm ``sqrt(N^2 + E^2)`` of an (n, 3) error."""
    return np.hypot(e[:, 0], e[:, 1])


def sweep_figure(rates_dps: Sequence[float], metrics: Mapping[str, Mapping[str, FloatArray]],
                 cins: Mapping[str, Mapping[str, float]], fit: Mapping[str, float],
                 labels: Mapping[str, str], path: Path, duration_s: float) -> Path:
    """The Omega sweep: horizontal position and attitude error against the table rate.

    Parameters
    ----------
    rates_dps : sequence of float
        Table rates [deg/s].
    metrics : mapping
        ``component -> {"position_m": (k,), "attitude_rad": (k,)}`` at each rate.
    cins : mapping
        ``component -> {"position_m": float, "attitude_rad": float}`` without rotation.
    fit : mapping
        ``a`` [m per rad/s], ``b`` [m rad/s], ``omega_opt_dps``, ``e_opt_m`` of the
        trade-off ``a Omega + b / Omega``; ``preset_best_dps`` the best sweep point of the
        whole preset.
    labels : mapping
        ``component -> legend label``.
    path : Path
    duration_s : float
        The run length (the metric's time).
    """
    w = np.asarray(rates_dps, dtype=float)
    colors = {"induced": "tab:red", "modulated": "tab:green", "axis": "tab:gray",
              "preset": "tab:purple"}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12.5, 5.4), dpi=DPI)
    mins = duration_s / 60.0
    for comp, m in metrics.items():
        c = colors.get(comp, None)
        ax1.loglog(w, m["position_m"], "o-", color=c, label=labels[comp])
        ax2.loglog(w, np.rad2deg(m["attitude_rad"]), "o-", color=c, label=labels[comp])
        if comp in cins:
            ax1.axhline(cins[comp]["position_m"], color=c, linestyle=":", linewidth=1.2)
            ax2.axhline(np.rad2deg(cins[comp]["attitude_rad"]), color=c, linestyle=":",
                        linewidth=1.2)
    wf = np.geomspace(w.min(), w.max(), 200)
    a, b = fit["a"], fit["b"]
    Wf = np.deg2rad(wf)
    ax1.loglog(wf, a * Wf + b / Wf, color="black", linestyle="--", linewidth=1.0,
               label="fit a*Omega + b/Omega")
    ax1.axvline(fit["omega_opt_dps"], color="0.4", linestyle="-.", linewidth=1.0)
    ax1.annotate(f"trade-off optimum\n{fit['omega_opt_dps']:.2g} deg/s",
                 (fit["omega_opt_dps"], fit["e_opt_m"]), textcoords="offset points",
                 xytext=(8, -30), fontsize=8)
    ax1.set_xlabel("table rate Omega [deg/s]")
    ax1.set_ylabel(f"horizontal position error at {mins:g} min [m]")
    ax1.set_title("Horizontal position error (full mechanization)", fontsize=10)
    ax2.set_xlabel("table rate Omega [deg/s]")
    ax2.set_ylabel(f"largest attitude error over {mins:g} min [deg]")
    ax2.set_title("Attitude error (full mechanization)", fontsize=10)
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8, loc="best")
    fig.suptitle("Table-rate sweep, rotation about x on the MEMS preset (ADIS16465-1), "
                 "Earth rotation on; dotted: CINS", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save(fig, path)
    return path


def schemes_figure(runs: Sequence[Run], path: Path) -> Path:
    """The rotation schemes: horizontal position error over time and both errors at the end.

    Parameters
    ----------
    runs : sequence of Run
        One per scheme, same duration (labels are the scheme names).
    path : Path
    """
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 5.2), dpi=DPI,
                                        gridspec_kw={"width_ratios": [1.4, 1, 1]})
    cmap = plt.get_cmap("tab10")
    names = [r.label for r in runs]
    pos_end, att_end = [], []
    for i, r in enumerate(runs):
        h = horizontal(r.full["position"])
        pos = h > 0.0
        ax1.semilogy(r.t[pos] / 60.0, h[pos], color=cmap(i), label=r.label)
        pos_end.append(h[-1])
        att_end.append(np.rad2deg(np.linalg.norm(r.full["attitude"][-1])))
    T = runs[0].t[-1] / 60.0
    ax1.set_ylim(bottom=0.1)
    ax1.set_xlabel("time [min]")
    ax1.set_ylabel("horizontal position error [m]")
    ax1.set_title("Horizontal position error (full mechanization)", fontsize=10)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    y = np.arange(len(runs))
    for ax, vals, xl in ((ax2, pos_end, f"horizontal position error at {T:g} min [m]"),
                         (ax3, att_end, f"attitude error at {T:g} min [deg]")):
        ax.barh(y, vals, color=[cmap(i) for i in range(len(runs))])
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_yticks(y, names, fontsize=9)
        ax.invert_yaxis()
        ax.set_xlabel(xl)
        ax.grid(True, axis="x", which="both", alpha=0.3)
        for yi, v in zip(y, vals, strict=True):
            ax.text(v, yi, f" {v:.3g}", va="center", fontsize=8)
    fig.suptitle("Rotation schemes on the MEMS preset (ADIS16465-1), Earth rotation on, "
                 "table rate 36 deg/s about x (North) unless stated", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save(fig, path)
    return path


def source_name(source: str) -> str:
    """Human-readable error source."""
    return SOURCES.get(source, source)


def long_figure(series: Mapping[str, Sequence[tuple[str, FloatArray, FloatArray]]],
                names: Mapping[str, str], path: Path, hours: float) -> Path:
    """Horizontal position error over hours, one panel per group of the long section.

    Parameters
    ----------
    series : mapping
        Group -> ``(scheme label, t [h], horizontal error [m])`` per run.
    names : mapping
        Group -> panel title.
    path : Path
    hours : float
        Length of the runs [h].
    """
    groups = list(series)
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups), 4.6), dpi=DPI,
                             squeeze=False)
    cmap = plt.get_cmap("tab10")
    for ax, g in zip(axes[0], groups, strict=True):
        for i, (label, t_h, hz) in enumerate(series[g]):
            pos = hz > 0.0
            ax.semilogy(t_h[pos], hz[pos], color=cmap(i), label=label, lw=1.0)
        ax.set_title(names[g], fontsize=9)
        ax.set_xlabel("time [h]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("horizontal position error [m]")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Long endurance on the ship, {hours:g} h, vertical channel fixed, Earth "
                 "rotation on", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save(fig, path)
    return path


_BIAS_LABELS = ("gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z")


def filter_figure(series: Mapping[str, tuple[FloatArray, FloatArray, FloatArray]],
                  consistency: Mapping[str, object], path: Path) -> Path:
    """The filter section: bias sigmas over time (CINS against RINS) and the NEES band.

    Parameters
    ----------
    series : mapping
        Scheme label -> ``(t [s], sigma / initial sigma, shape (m, 6), unused)``.
    consistency : mapping
        ``t_s``, ``mean_nees``, ``band`` (lo, hi) and ``runs`` of the NEES check.
    path : Path
    """
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.4), dpi=DPI)
    cmap = plt.get_cmap("tab10")
    styles = ("--", "-")
    for s, (label, (t, ratio, _)) in enumerate(series.items()):
        for i in range(ratio.shape[1]):
            axes[0].semilogy(t, ratio[:, i], ls=styles[s % 2], color=cmap(i), lw=1.0,
                             label=f"{_BIAS_LABELS[i]}, {label}")
    axes[0].set_xlabel("time [s]")
    axes[0].set_ylabel("bias sigma / initial sigma")
    axes[0].set_title("Self-calibration on a stationary base (dashed: CINS)", fontsize=9)
    axes[0].grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=6, ncol=2)
    t = np.asarray(consistency["t_s"])
    mean = np.asarray(consistency["mean_nees"])
    lo, hi = consistency["band"]  # type: ignore[misc]
    axes[1].plot(t, mean, color="k", lw=1.0, label="mean NEES (15 states)")
    axes[1].axhspan(lo, hi, color="tab:green", alpha=0.2, label="chi-square 95 % band")
    axes[1].set_xlabel("time [s]")
    axes[1].set_title(f"Consistency over {consistency['runs']} runs", fontsize=9)
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
    return path
