"""The campaign's files beside its store: campaign.json, fan charts, CEP curves, index.html.

Figures in the style of :mod:`rins_nav.report.style` (its units, colours and writer); the
page with :mod:`rins_nav.report.html`'s style sheet.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.campaign import store
from rins_nav.campaign.engine import nav_states
from rins_nav.campaign.plan import CHANNELS, CampaignPlan
from rins_nav.core.kalman import chi2_band
from rins_nav.report import style
from rins_nav.report.html import CSS, esc

plt = style.plt

JSON_NAME = "campaign.json"
HTML_NAME = "index.html"
CEP_FIGURE = "cep.png"
THEORY_FIGURE = "theory.png"
THEORY_WINDOW_S = 600.0
"""The ratio to the closed form is summarised over the stamps up to this time (the open-loop
form's validity: short against the Schuler period; :mod:`rins_nav.campaign.theory`)."""
_FAN_LABEL = {"attitude_rad": ("attitude", "|attitude error|"),
              "horizontal_velocity_mps": ("velocity", "horizontal velocity error"),
              "horizontal_position_m": ("position", "horizontal position error")}


def fan_figure_name(cell: str) -> str:
    """File name of a cell's fan chart."""
    safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in cell)
    return f"fan_{safe}.png"


def _fan_panel(ax: Any, t_min: np.ndarray, fan: np.ndarray, scale: float, color: str,
               title: str) -> None:
    lo95, lo68, med, hi68, hi95 = (fan[i] / scale for i in range(5))
    ax.fill_between(t_min, lo95, hi95, color=color, alpha=0.18, lw=0, label="95 %")
    ax.fill_between(t_min, lo68, hi68, color=color, alpha=0.35, lw=0, label="68 %")
    ax.plot(t_min, med, color=color, lw=1.3, label="median")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)


def fan_figure(ds: Any, ref: int, cell: int, path: Path) -> Path:
    """Fan chart of one cell beside the CINS reference cell (or alone when it is one)."""
    names = [str(c) for c in ds["cell"].values]
    t_min = np.asarray(ds["time"].values) / 60.0
    fan = np.asarray(ds["fan"].values)  # (cell, quantity, quantile, time)
    cols = [ref, cell] if ref != cell else [cell]
    fig, axes = plt.subplots(3, len(cols), figsize=(5.2 * len(cols), 8.0), sharex=True,
                             squeeze=False, dpi=style.DPI)
    for q, qname in enumerate(store.FAN_QUANTITIES):
        quantity, label = _FAN_LABEL[qname]
        top = float(np.nanmax(fan[cols, q, -1, :])) if fan.size else 1.0
        unit, scale = style.display_unit(quantity, top)
        for j, c in enumerate(cols):
            color = style.CINS_COLOR if c == ref else style.RINS_COLOR
            ax = axes[q, j]
            _fan_panel(ax, t_min, fan[c, q], scale, color, f"{names[c]}: {label}")
            ax.set_ylim(0.0, 1.05 * top / scale if top > 0 else 1.0)
            ax.set_ylabel(f"[{unit}]")
            if q == 2:
                ax.set_xlabel("time [min]")
            if q == 0 and j == 0:
                ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{names[cell]} beside {names[ref]}: median, 68 % and 95 % of the ensemble "
                 f"({ds.sizes['run']} runs)", fontsize=10)
    fig.tight_layout()
    style.save(fig, path)
    return path


def cep_figure(ds: Any, path: Path) -> Path:
    """CEP50 (dashed) and CEP95 (solid) of the horizontal position over time, every cell."""
    names = [str(c) for c in ds["cell"].values]
    t_min = np.asarray(ds["time"].values) / 60.0
    c50 = np.asarray(ds["cep50_m"].values)
    c95 = np.asarray(ds["cep95_m"].values)
    unit, scale = style.display_unit("position", float(np.nanmax(c95)) if c95.size else 1.0)
    fig, ax = plt.subplots(figsize=(8.0, 4.8), dpi=style.DPI)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, n in enumerate(names):
        col = colors[i % len(colors)]
        ax.plot(t_min, c95[i] / scale, color=col, lw=1.4, label=f"{n} CEP95")
        ax.plot(t_min, c50[i] / scale, color=col, lw=1.0, ls="--", label=f"{n} CEP50")
    ax.set_xlabel("time [min]")
    ax.set_ylabel(f"horizontal position error [{unit}]")
    ax.set_title("CEP50 (dashed) and CEP95 (solid) over time", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    style.save(fig, path)
    return path


def attitude_theory(ds: Any, plan: CampaignPlan,
                    curves: list[np.ndarray | None]) -> list[dict[str, Any]]:
    """Per cell without a filter: the ensemble RMS of ``|attitude error|`` and its closed form.

    The ensemble value at each stamp is ``sqrt(rms_N^2 + rms_E^2 + rms_D^2)`` of the store;
    the closed form ``curves[i]`` is :func:`rins_nav.campaign.theory.attitude_rms_theory`
    (the engine computes them, :func:`rins_nav.campaign.theory.closed_form_curves`). The
    ratio is summarised (median, range) over the stamps after the first up to
    :data:`THEORY_WINDOW_S`; its sampling error is about ``1 / sqrt(2 runs)`` or less.
    """
    t = np.asarray(ds["time"].values, dtype=float)
    rms = np.asarray(ds["rms"].sel(channel=["att_n", "att_e", "att_d"]).values)  # (c, t, 3)
    out = []
    for i, c in enumerate(plan.cells):
        theory = curves[i]
        if theory is None:
            continue
        ens = np.sqrt(np.sum(rms[i] ** 2, axis=-1))
        w = (t > 0.0) & (t <= THEORY_WINDOW_S + 1e-9) & (theory > 0.0)
        ratio = ens[w] / theory[w]
        out.append({"cell": c.name, "t_s": t.tolist(), "ensemble_rad": ens.tolist(),
                    "theory_rad": theory.tolist(),
                    "ratio_median": float(np.median(ratio)) if ratio.size else None,
                    "ratio_range": [float(ratio.min()), float(ratio.max())] if ratio.size
                    else None, "window_s": THEORY_WINDOW_S,
                    "sampling_error": 1.0 / math.sqrt(2.0 * plan.runs)})
    return out


def theory_figure(rows: list[dict[str, Any]], path: Path) -> Path:
    """Ensemble RMS of ``|attitude error|`` (solid) against its closed form (dashed), log-log."""
    fig, ax = plt.subplots(figsize=(8.0, 4.8), dpi=style.DPI)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, r in enumerate(rows):
        t = np.asarray(r["t_s"])
        keep = t > 0.0
        col = colors[i % len(colors)]
        ax.loglog(t[keep], np.asarray(r["ensemble_rad"])[keep], color=col, lw=1.4,
                  label=f"{r['cell']} ensemble")
        ax.loglog(t[keep], np.asarray(r["theory_rad"])[keep], color=col, lw=1.0, ls="--",
                  label=f"{r['cell']} closed form")
    ax.axvline(THEORY_WINDOW_S, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("RMS |attitude error| [rad]")
    ax.set_title("Ensemble against the open-loop closed form (gyro errors of the population)",
                 fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    style.save(fig, path)
    return path


def _final_rows(plan: CampaignPlan, final: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for c, f in zip(plan.cells, final, strict=True):
        rms = f["rms"]
        rows.append({
            "cell": c.name, "mode": c.mode,
            "cep50_m": store.finite_or_none(f["cep50_m"]),
            "cep95_m": store.finite_or_none(f["cep95_m"]),
            "attitude_rms_deg": [math.degrees(x) for x in rms[0:3]],
            "attitude_p95_deg": [math.degrees(x) for x in f["p95_abs"][0:3]],
            "velocity_rms_mps": rms[3:6], "position_rms_m": rms[6:9],
        })
    return rows


def final_table_markdown(summary: dict[str, Any]) -> str:
    """The final-time table as Markdown (README, page)."""
    t = summary["duration_s"]
    lines = [f"| cell | mode | CEP50 at {t:g} s [m] | CEP95 at {t:g} s [m] | "
             "attitude error RMS N/E/D [deg] |", "|---|---|---|---|---|"]
    for r in summary["final"]:
        att = " / ".join(f"{x:.3g}" for x in r["attitude_rms_deg"])
        lines.append(f"| {r['cell']} | {r['mode']} | {r['cep50_m']:.4g} | "
                     f"{r['cep95_m']:.4g} | {att} |")
    return "\n".join(lines)


def final_table_text(summary: dict[str, Any]) -> str:
    """The final-time table for the terminal."""
    w = max(8, *(len(r["cell"]) for r in summary["final"]))
    lines = [f"{'cell':<{w}}  mode  {'CEP50 [m]':>11}  {'CEP95 [m]':>11}  att RMS N/E/D [deg]"]
    for r in summary["final"]:
        att = " ".join(f"{x:8.3g}" for x in r["attitude_rms_deg"])
        lines.append(f"{r['cell']:<{w}}  {r['mode']:<4}  {r['cep50_m']:11.4g}  "
                     f"{r['cep95_m']:11.4g}  {att}")
    return "\n".join(lines)


def filter_consistency(ds: Any, plan: CampaignPlan) -> list[dict[str, Any]]:
    """Per filtered cell: the ensemble mean of ``nees_nav`` against its chi-square band.

    A consistent filter keeps the mean NEES per degree of freedom of ``R`` runs of ``k``
    states inside ``chi2_band(R k) / (R k)`` for about 95 % of the stamps (the first, the
    known initial state, left out).
    """
    mean = np.asarray(ds["mean"].sel(channel="nees_nav").values)  # (cell, time)
    out = []
    for i, c in enumerate(plan.cells):
        m = mean[i, 1:]
        if not np.all(np.isfinite(m)):
            continue
        k = len(nav_states(c.run_scenario(0)))
        lo, hi = chi2_band(plan.runs * k)
        lo, hi = lo / (plan.runs * k), hi / (plan.runs * k)
        out.append({"cell": c.name, "states": k, "band": [lo, hi],
                    "inside": float(np.mean((m >= lo) & (m <= hi))),
                    "mean_nees_final": float(m[-1])})
    return out


def write_outputs(out: Path, plan: CampaignPlan, result: dict[str, Any], *, computed: int,
                  wall_s: float) -> dict[str, Any]:
    """Write campaign.json, the figures and index.html; returns the summary."""
    ds = store.open_dataset(out / store.STORE_NAME)
    ref = next((i for i, c in enumerate(plan.cells) if c.mode == "cins"), 0)
    figs = [fan_figure(ds, ref, i, out / fan_figure_name(c.name))
            for i, c in enumerate(plan.cells) if i != ref or len(plan.cells) == 1]
    cep_figure(ds, out / CEP_FIGURE)
    sc = plan.base
    runs_s = result["runs_s"]
    summary: dict[str, Any] = {
        "settings": plan.settings(),
        "store": store.STORE_NAME,
        "versions": store.versions(),
        "duration_s": float(sc.world.duration_s),
        "imu_rate_hz": float(sc.imu.rate_hz), "output_rate_hz": float(sc.nav.output_rate_hz),
        "channels": list(CHANNELS),
        "engine": result["engine"], "workers": result["workers"],
        "computed_runs": computed,
        "timing_s": {"runs": runs_s, "statistics": result["stats_s"], "wall": wall_s,
                     "per_run_cell_compute": (result["task_seconds"]
                                              / max(1, computed * len(plan.cells))),
                     "runs_per_s": computed / runs_s if runs_s > 0 else None},
        "final": _final_rows(plan, result["final"]),
        "figures": [p.name for p in figs] + [CEP_FIGURE],
    }
    cons = filter_consistency(ds, plan)
    if cons:
        summary["filter_consistency"] = cons
    theory = attitude_theory(ds, plan, result["theory_rad"])
    if theory:
        theory_figure(theory, out / THEORY_FIGURE)
        summary["figures"].append(THEORY_FIGURE)
        summary["attitude_theory"] = [{k: v for k, v in r.items()
                                       if k not in ("t_s", "ensemble_rad", "theory_rad")}
                                      for r in theory]
    (out / JSON_NAME).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / HTML_NAME).write_text(render(summary), encoding="utf-8")
    return summary


def render(summary: dict[str, Any]) -> str:
    """index.html: settings, the final-time table, the fan charts and the CEP curves."""
    st = summary["settings"]
    tm = summary["timing_s"]
    rows = "".join(
        f"<tr><td>{esc(r['cell'])}</td><td>{esc(r['mode'])}</td>"
        f'<td class="num">{r["cep50_m"]:.4g}</td><td class="num">{r["cep95_m"]:.4g}</td>'
        + "".join(f'<td class="num">{x:.3g}</td>' for x in r["attitude_rms_deg"])
        + "".join(f'<td class="num">{x:.3g}</td>' for x in r["velocity_rms_mps"][:2])
        + "</tr>" for r in summary["final"])
    vary = "; ".join(f"{k} = {', '.join(v)}" for k, v in st["vary"]) or "none"
    figs = "".join(f'<figure><img src="{esc(f)}" alt="{esc(f)}"></figure>'
                   for f in summary["figures"])
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>rins campaign</title>", f"<style>{CSS}</style></head><body><main>",
        "<h1>rins campaign: error statistics over a population of IMUs</h1>",
        f"<p class='small'>{st['runs']} runs per cell, seed {st['seed']}, "
        f"{summary['duration_s']:g} s at {summary['imu_rate_hz']:g} Hz, files "
        f"{esc(', '.join(st['params']))}, overrides {esc(' '.join(st['overrides']) or 'none')}"
        f", grid {esc(vary)}. Engine {esc(summary['engine'])} with {summary['workers']} "
        f"workers; runs {tm['runs']:.1f} s, statistics {tm['statistics']:.1f} s. Every run "
        "of a cell uses the same unit and noise as the same run of every other cell (common "
        "random numbers).</p>",
        "<h2>At the end of the run</h2>",
        "<table><tr><th>cell</th><th>mode</th><th>CEP50 [m]</th><th>CEP95 [m]</th>"
        "<th>att RMS N [deg]</th><th>E [deg]</th><th>D [deg]</th><th>vel RMS N [m/s]</th>"
        "<th>E [m/s]</th></tr>" + rows + "</table>",
        *([] if not summary.get("filter_consistency") else [
            "<h2>Filter consistency</h2><p>Mean NEES per degree of freedom of the navigation "
            "states over the runs against the chi-square 95 % band: "
            + "; ".join(f"{esc(r['cell'])}: inside for {100.0 * r['inside']:.0f} % of the "
                        f"stamps (band {r['band'][0]:.2f} to {r['band'][1]:.2f}, final "
                        f"{r['mean_nees_final']:.2f})"
                        for r in summary["filter_consistency"]) + ".</p>"]),
        *([] if not summary.get("attitude_theory") else [
            "<h2>Ensemble against theory</h2><p>RMS of the attitude error magnitude over the "
            "runs against its closed form (the open-loop integral of the population's gyro "
            "errors through the cell's body and table: turn-on bias, scale factor and "
            "misalignment spreads, white noise, bias instability, rate random walk; "
            f"<code>{THEORY_FIGURE}</code>). Ratio ensemble / closed form up to "
            f"{THEORY_WINDOW_S:g} s (sampling error about "
            f"{summary['attitude_theory'][0]['sampling_error']:.1%}): "
            + "; ".join(f"{esc(r['cell'])} median {r['ratio_median']:.3f} (range "
                        f"{r['ratio_range'][0]:.3f} to {r['ratio_range'][1]:.3f})"
                        for r in summary["attitude_theory"] if r["ratio_median"] is not None)
            + ". Beyond the Schuler and Earth-rate time scales the mechanization departs "
            "from the open-loop form.</p>"]),
        "<h2>Fan charts and CEP over time</h2>",
        "<p>Median and the 68 % and 95 % bands of each magnitude over the runs, the CINS "
        "reference (blue) beside each cell (red).</p>", figs,
        f"<p class='small'>Data: <a href='{store.STORE_NAME}'>{store.STORE_NAME}</a> "
        "(xarray.open_zarr), <a href='campaign.json'>campaign.json</a>.</p>",
        "</main></body></html>",
    ]
    return "\n".join(parts) + "\n"
