"""``rins report``: the paper's figures 2-10 and Tables 4-6 from rins's own runs, and more.

Beyond the paper: Earth rotation on, a table-rate sweep, the rotation schemes.

Writes into ``--out`` (default ``runs/report``)::

    index.html                           everything on one page (open it in a browser)
    fig02_gyro_bias_attitude.png ...     the paper's figures 2-10
    earth_fig05_... earth_fig08_...      the gyro figures again with Earth rotation on
    effects_open_loop.{csv,md}           Tables 4-6, the paper's open-loop view
    effects_full_mechanization.{csv,md}  Tables 4-6, full strapdown mechanization
    effects_earth_open_loop.{csv,md}, effects_earth_full_mechanization.{csv,md}
    effects_summary.md                   every cell in one table: the print and rins's classes
    omega_sweep.{png,csv,md}             the table-rate trade-off on the MEMS preset
    schemes.{png,csv,md}                 rotation schemes side by side on the preset
    report.json                          settings, timings, the trade-off numbers
    long_endurance.{png,csv,md}          with --long: the ship for hours (rins_nav.report.long)
    filter.{png,md}                      the navigation filter: alignment, self-calibration,
                                         consistency (rins_nav.report.filter)

``--quick`` shortens every run to 60 s (six revolutions) and thins the sweep, for tests.
``--long`` adds the long-endurance section (``--long-hours``, default 72 h: its 20 runs
take about six minutes on a shared two-core machine, in constant memory).
"""

from __future__ import annotations

import itertools
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.report import cases, effects, figures, html, long, paper_tables, tables
from rins_nav.report import filter as filter_section
from rins_sim.errors import ConfigError

__all__ = ["make_report", "check_memory"]

EARTH_FIGURES: tuple[int, ...] = (5, 8)
"""Paper figures redrawn with Earth rotation on (the gyro scale-factor and misalignment
cases, where the paper's analysis has Earth-rate terms its simulation left out)."""

TABLE_FILES: dict[tuple[str, str], str] = {
    ("paper", "open-loop"): "effects_open_loop",
    ("paper", "full mechanization"): "effects_full_mechanization",
    ("earth", "open-loop"): "effects_earth_open_loop",
    ("earth", "full mechanization"): "effects_earth_full_mechanization",
}
"""(run group, view) -> file stem of the effect table."""


MEMORY_FRACTION = 0.8
"""Share of the available memory the runs a report holds may take (:func:`check_memory`)."""
_HELD_FLOATS_PER_ROW = 1 + 3 * 9
"""Floats a finished run keeps per output row: time, and 9 errors in each of 3 views."""
_RUN_FLOATS_PER_ROW = 80
"""Floats a run in progress needs per output row on top (selections, errors, copies)."""


def available_memory_bytes() -> int | None:
    """``MemAvailable`` of ``/proc/meminfo`` [bytes], None where there is none."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def check_memory(plan: cases.Plan, available: int | None = None) -> int:
    """Refuse a plan whose runs would not fit in memory; return the estimate [bytes].

    The report keeps every run's error rows (at ``nav.output_rate_hz``, three views) for the
    figures and tables until the end, and a run in progress needs about three times that
    for itself, so the estimate is ``8 * (28 * sum(rows) + 80 * max(rows))`` bytes with
    ``rows = duration_s * output_rate_hz + 2`` per run. The cases come from ``--config``,
    so their durations are the user's.

    Raises
    ------
    ConfigError
        When the estimate passes :data:`MEMORY_FRACTION` of the available memory.
    """
    rows = [job.scenario.world.duration_s * job.scenario.nav.output_rate_hz + 2.0
            for job in plan.jobs]
    need = int(8 * (_HELD_FLOATS_PER_ROW * sum(rows) + _RUN_FLOATS_PER_ROW * max(rows)))
    avail = available_memory_bytes() if available is None else available
    if avail is not None and need > MEMORY_FRACTION * avail:
        longest = max(plan.jobs, key=lambda j: j.scenario.world.duration_s).scenario
        fit = plan.duration_s * MEMORY_FRACTION * avail / need
        raise ConfigError(
            f"--config: the report's {len(plan.jobs)} runs of {plan.duration_s:g} s would "
            f"hold {sum(rows):.3g} error rows, about {need / 1e9:.3g} GB, more than "
            f"{MEMORY_FRACTION:.0%} of the {avail / 1e9:.3g} GB available (from "
            f"shared.duration_s = {longest.world.duration_s:g} s "
            f"({longest.origin('shared.duration_s')}) at nav.output_rate_hz = "
            f"{longest.nav.output_rate_hz:g} Hz); cases of at most about {fit:.3g} s fit")
    return need


def _effects_by_channel(rows: list[effects.EffectRow], source: str, quantity: str
                        ) -> dict[str, effects.Effect]:
    return {r.channel: r.effect for r in rows if r.source == source and r.quantity == quantity}


def _sweep(plan: cases.Plan, runs: dict[str, cases.Run]) -> dict[str, Any]:
    """Metrics and trade-off fit of the Omega sweep."""
    rates = np.asarray(plan.sweep_rates_dps)
    comps = list(dict.fromkeys(k.split("@")[0] for k in runs))
    base = next(iter(runs.values())).scenario
    labels = {k: v[0] for k, v in cases.sweep_components(base).items()}
    metrics: dict[str, dict[str, np.ndarray]] = {}
    cins: dict[str, dict[str, float]] = {}

    def one(r: cases.Run) -> dict[str, float]:
        return {"position_m": float(figures.horizontal(r.full["position"])[-1]),
                "attitude_rad": float(np.max(np.linalg.norm(r.full["attitude"], axis=1)))}

    for comp in comps:
        vals = [one(runs[f"{comp}@{w:g}"]) for w in rates]
        metrics[comp] = {k: np.array([v[k] for v in vals]) for k in ("position_m",
                                                                      "attitude_rad")}
        cins[comp] = one(runs[f"{comp}@cins"])
    W = np.deg2rad(rates)
    # the two laws: induced ~ a Omega, modulated ~ b / Omega (geometric-mean fits)
    a = float(np.exp(np.mean(np.log(metrics["induced"]["position_m"] / W))))
    b = float(np.exp(np.mean(np.log(metrics["modulated"]["position_m"] * W))))
    w_opt = math.sqrt(b / a)
    slope_ind = float(np.polyfit(np.log(W), np.log(metrics["induced"]["position_m"]), 1)[0])
    slope_mod = float(np.polyfit(np.log(W), np.log(metrics["modulated"]["position_m"]), 1)[0])
    best = int(np.argmin(metrics["preset"]["position_m"]))
    # the unmodulated floor (biases on the rotation axis) and where the induced error passes it
    floor = float(np.exp(np.mean(np.log(metrics["axis"]["position_m"]))))
    fit = {"a": a, "b": b, "omega_opt_dps": math.degrees(w_opt), "e_opt_m": 2 * math.sqrt(a * b),
           "slope_induced": slope_ind, "slope_modulated": slope_mod,
           "preset_best_dps": float(rates[best]),
           "preset_best_m": float(metrics["preset"]["position_m"][best]),
           "preset_cins_m": cins["preset"]["position_m"], "axis_floor_m": floor,
           "omega_knee_dps": math.degrees(floor / a)}
    return {"rates_dps": rates, "metrics": metrics, "cins": cins, "fit": fit,
            "labels": labels}


def _sweep_tables(sw: dict[str, Any], duration_s: float) -> tuple[str, str]:
    comps = list(sw["metrics"])
    head = ["rate_dps"] + [f"{c}_{m}" for c in comps for m in ("position_m", "attitude_deg")]
    lines = [",".join(head)]
    md = ["| Omega [deg/s] | " + " | ".join(
        f"{sw['labels'][c]}: horiz. pos. [m] / max att. [deg]" for c in comps) + " |",
        "|---" * (1 + len(comps)) + "|"]
    rows = [(f"{w:g}", [(sw["metrics"][c]["position_m"][i],
                         math.degrees(sw["metrics"][c]["attitude_rad"][i])) for c in comps])
            for i, w in enumerate(sw["rates_dps"])]
    rows.append(("CINS", [(sw["cins"][c]["position_m"], math.degrees(
        sw["cins"][c]["attitude_rad"])) for c in comps]))
    for name, vals in rows:
        lines.append(",".join([name] + [f"{x:.6g}" for pair in vals for x in pair]))
        md.append(f"| {name} | " + " | ".join(f"{p:.3g} / {q:.3g}" for p, q in vals) + " |")
    f = sw["fit"]
    md.append("")
    md.append(f"At {duration_s / 60:g} min: induced error ~ Omega^{f['slope_induced']:.2f}, "
              f"modulated residual ~ Omega^{f['slope_modulated']:.2f}; "
              f"a Omega + b/Omega is smallest at Omega* = sqrt(b/a) = "
              f"{f['omega_opt_dps']:.3g} deg/s ({f['e_opt_m']:.3g} m). The whole preset is "
              f"best at {f['preset_best_dps']:.3g} deg/s among the sweep points "
              f"({f['preset_best_m']:.3g} m; CINS {f['preset_cins_m']:.3g} m). Its larger "
              f"error is the bias along the rotation axis, which rotation cannot modulate "
              f"({f['axis_floor_m']:.3g} m), below about {f['omega_knee_dps']:.2g} deg/s, and "
              "the induced scale-factor error above.")
    return "\n".join(lines) + "\n", "\n".join(md) + "\n"


def _schemes(runs: dict[str, cases.Run]) -> tuple[list[dict[str, Any]], str, str]:
    recs = []
    for key, r in runs.items():
        recs.append({
            "key": key, "scheme": r.label,
            "horizontal_position_m": float(figures.horizontal(r.full["position"])[-1]),
            "attitude_deg": math.degrees(float(np.linalg.norm(r.full["attitude"][-1]))),
            "max_attitude_deg": math.degrees(float(np.max(np.linalg.norm(
                r.full["attitude"], axis=1)))),
            "open_loop_horizontal_position_m": float(figures.horizontal(
                r.open_loop["position"])[-1]) if r.open_loop else math.nan,
            "open_loop_attitude_deg": math.degrees(float(np.linalg.norm(
                r.open_loop["attitude"][-1]))) if r.open_loop else math.nan,
        })
    cols = list(recs[0])
    csv_text = ",".join(cols) + "\n" + "".join(
        ",".join(str(x) if isinstance(x, str) else f"{x:.6g}" for x in rec.values()) + "\n"
        for rec in recs)
    T = next(iter(runs.values())).t[-1] / 60.0
    md = [f"| scheme | horizontal position error at {T:g} min [m] | attitude error at "
          f"{T:g} min [deg] | largest attitude error [deg] | open-loop: position [m] / "
          "attitude [deg] |", "|---|---|---|---|---|"]
    for rec in recs:
        md.append(f"| {rec['scheme']} | {rec['horizontal_position_m']:.3g} | "
                  f"{rec['attitude_deg']:.3g} | {rec['max_attitude_deg']:.3g} | "
                  f"{rec['open_loop_horizontal_position_m']:.3g} / "
                  f"{rec['open_loop_attitude_deg']:.3g} |")
    return recs, csv_text, "\n".join(md) + "\n"


ProgressFn = Callable[[int, int, str], None]
"""``(done, total, what)``, e.g. :meth:`rins_nav.verbs.progress.Progress.update`."""


def make_report(out: Path, quick: bool = False, config_dir: Path | None = None,
                latitude_deg: float = 35.7, progress: ProgressFn | None = None,
                long_hours: float | None = None) -> dict[str, Any]:
    """Run everything and write the report.

    Parameters
    ----------
    out : Path
        Output directory (created).
    quick : bool
        Short runs (:data:`rins_nav.report.cases.QUICK_DURATION_S`) and a coarse sweep.
    config_dir : Path, optional
        The ``config/`` directory; default the source tree's.
    latitude_deg : float
        Latitude of the Earth-on runs.
    progress : callable, optional
        ``progress(done, total, what)`` after each run, figure and section.
    long_hours : float, optional
        Add the long-endurance section with runs of this many hours
        (:mod:`rins_nav.report.long`); None leaves it out.

    Returns
    -------
    dict
        The summary also written to ``report.json``.
    """
    t0 = time.perf_counter()
    config_dir = cases.repo_root() / "config" if config_dir is None else config_dir
    out.mkdir(parents=True, exist_ok=True)
    plan = cases.make_plan(config_dir, quick, latitude_deg)
    check_memory(plan)
    n_fig = len(paper_tables.FIGURES) + len(EARTH_FIGURES) + 2
    total = len(plan.jobs) + n_fig + 1
    if long_hours is not None:
        total += len(long.plan(config_dir, long_hours))
    total += filter_section.plan(quick)
    done = itertools.count(1)

    def step(what: str) -> None:
        n = next(done)
        if progress is not None:
            progress(n, total, what)

    results = cases.run_plan(plan, step)
    t_runs = time.perf_counter() - t0
    earth_label = {"paper": "Earth rotation off (as the paper's simulations)",
                   "earth": f"Earth rotation on, latitude {latitude_deg:g} deg"}
    rows = _effect_tables(out, results, earth_label, plan.duration_s)
    figs = _paper_figures(out, plan, results, rows, earth_label, step)
    sw = _sweep(plan, results["sweep"])
    figures.sweep_figure(sw["rates_dps"], sw["metrics"], sw["cins"], sw["fit"], sw["labels"],
                         out / "omega_sweep.png", plan.duration_s)
    sweep_csv, sweep_md = _sweep_tables(sw, plan.duration_s)
    (out / "omega_sweep.csv").write_text(sweep_csv, encoding="utf-8")
    (out / "omega_sweep.md").write_text(sweep_md, encoding="utf-8")
    step("figure omega_sweep.png")

    figures.schemes_figure(list(results["schemes"].values()), out / "schemes.png")
    scheme_recs, schemes_csv, schemes_md = _schemes(results["schemes"])
    (out / "schemes.csv").write_text(schemes_csv, encoding="utf-8")
    (out / "schemes.md").write_text(schemes_md, encoding="utf-8")
    step("figure schemes.png")

    long_sec = None if long_hours is None else long.run_section(config_dir, out, long_hours,
                                                                step)
    filter_sec = filter_section.run_section(config_dir, out, latitude_deg, quick, step)
    summary: dict[str, Any] = {
        "quick": quick, "duration_s": plan.duration_s, "latitude_deg": latitude_deg,
        "table_rate_dps": plan.jobs[1].scenario.turntable.rate_dps, "runs": len(plan.jobs),
        "runs_wall_s": t_runs, "wall_s": time.perf_counter() - t0,
        "figures": [f["file"] for f in figs] + ["omega_sweep.png", "schemes.png"],
        "tables": {stem: [f"{stem}.csv", f"{stem}.md"] for stem in TABLE_FILES.values()},
        "sweep": {k: v for k, v in sw["fit"].items()},
        "schemes": scheme_recs,
        "disagreements": {stem: sum(1 for r in rows[key] if r.agrees is False)
                          for key, stem in TABLE_FILES.items()},
        "index": str(out / "index.html"),
    }
    summary["filter"] = {k: filter_sec[k] for k in ("alignment", "self_calibration",
                                                     "consistency", "wall_s")}
    summary["figures"].append("filter.png")
    if long_sec is not None:
        summary["long_endurance"] = {"hours": long_sec["hours"], "wall_s": long_sec["wall_s"],
                                     "records": long_sec["records"]}
        summary["figures"].append("long_endurance.png")
    page = html.render(summary=summary, rows=rows, figs=figs, table_files=TABLE_FILES,
                       earth_label=earth_label, sweep_md=sweep_md, schemes=scheme_recs,
                       rule_text=effects.RULE_TEXT,
                       long_html="" if long_sec is None else long_sec["html"],
                       filter_html=filter_sec["html"])
    (out / "index.html").write_text(page, encoding="utf-8")
    (out / "report.json").write_text(json.dumps(summary, indent=2, default=float) + "\n",
                                     encoding="utf-8")
    step("index.html")
    return summary


def _effect_tables(out: Path, results: dict[str, Any], earth_label: dict[str, str],
                   duration_s: float) -> dict[tuple[str, str], list[effects.EffectRow]]:
    """Write the effect tables (Tables 4-6 in each view and group) and their summary."""
    rows: dict[tuple[str, str], list[effects.EffectRow]] = {}
    for (group, view), stem in TABLE_FILES.items():
        rr = tables.effect_rows(results[group], view, earth_label[group])
        rows[(group, view)] = rr
        (out / f"{stem}.csv").write_text(effects.rows_to_csv(rr), encoding="utf-8")
        title = f"Tables 4-6, {view}, {earth_label[group]}"
        (out / f"{stem}.md").write_text(effects.rows_to_markdown(rr, title), encoding="utf-8")
    summary_md = effects.summary_markdown([
        ("rins open-loop", rows[("paper", "open-loop")]),
        ("rins full mechanization", rows[("paper", "full mechanization")]),
        ("open-loop, Earth on", rows[("earth", "open-loop")]),
        ("full mechanization, Earth on", rows[("earth", "full mechanization")]),
    ])
    (out / "effects_summary.md").write_text(
        f"Effect of rotating the IMU (about x = North, {duration_s:g} s runs, end at a "
        "whole number of revolutions) on each cell of the paper's Tables 4-6; **bold**: "
        "differs from the printed table (the reasons are in the detailed tables).\n\n"
        + summary_md, encoding="utf-8")
    return rows


def _paper_figures(out: Path, plan: cases.Plan, results: dict[str, Any],
                   rows: dict[tuple[str, str], list[effects.EffectRow]],
                   earth_label: dict[str, str], step: Callable[[str], None]
                   ) -> list[dict[str, str]]:
    """Draw figures 2-10 (and the Earth-on gyro figures); their index entries."""
    rate = plan.jobs[1].scenario.turntable.rate_dps
    figs: list[dict[str, str]] = []
    for group, numbers in (("paper", [f.number for f in paper_tables.FIGURES]),
                           ("earth", list(EARTH_FIGURES))):
        for number in numbers:
            fi = paper_tables.figure(number)
            by_view = {v.replace("full mechanization", "full"): _effects_by_channel(
                rows[(group, v)], fi.source, fi.quantity) for v in tables.VIEWS}
            prefix = "earth_" if group == "earth" else ""
            name = f"{prefix}fig{number:02d}_{fi.source}_{fi.quantity}.png"
            sub = (f"{earth_label[group]}; table rate {rate:g} deg/s about x (North); "
                   f"{plan.duration_s:g} s")
            figures.paper_figure(fi, results[group][f"{fi.source}_cins"],
                                 results[group][f"{fi.source}_rins"], out / name, by_view, sub)
            figs.append({"group": group, "number": str(number), "file": name,
                         "caption": fi.caption, "text": fi.text})
            step(f"figure {name}")
    return figs
