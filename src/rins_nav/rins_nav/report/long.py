"""The long-endurance section of ``rins report`` (``--long``): a ship, hours to days.

Runs (all on the ship of ``config/marine.yaml``: 15 kn, moderate sea, course change every 6 h,
vertical channel ``fixed`` at sea level, Earth rotation on; IMU and encoder at
:data:`LONG_RATE_HZ`, one output row per minute):

* two IMU presets, navigation grade (``presets/fog_navigation_grade.yaml``) and MEMS
  (``presets/adis16465_1.yaml``), each as a CINS and with the schemes of :data:`SCHEMES`
  (single-axis continuous, reversing and eight-position about the vertical, dual-axis
  sixteen-position);
* what each scheme cannot modulate, with numbers: the navigation-grade preset reduced to
  its rotation-axis (z) gyro bias alone, and to its gyro scale factors alone (which couple
  with the ship's own turning and the table's motion).

The table gives the horizontal position error at 1, 24 and 72 h (those within the run) and
at the end, and the heading error. The default length is the 72 h of :data:`DEFAULT_HOURS`
(the runs stream in constant memory; the section took 345 s on a shared two-core machine).
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.core.offline import run_offline
from rins_nav.report import figures, html
from rins_sim.world.scenario import Scenario, load_scenario

LONG_RATE_HZ = 20.0
"""IMU and encoder rate of the long runs [Hz] (ship motion below 0.2 Hz, table moves of
9 deg/s: 0.45 deg per sample, which the table-aided step integrates exactly)."""
DEFAULT_HOURS = 72.0
"""Default length of the long runs [h]."""
MARKS_H: tuple[float, ...] = (1.0, 24.0, 72.0)
"""Times of the table [h]."""

SCHEMES: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("CINS", "cins", ("turntable.scheme=none", "nav.mode=cins", "turntable.max_accel_dps2=0.0")),
    ("continuous about z, 6 deg/s", "continuous",
     ("turntable.scheme=continuous", "turntable.axis=z", "turntable.rate_dps=6.0",
      "turntable.max_accel_dps2=0.0")),
    ("reversing about z, 6 deg/s, every revolution", "reversing",
     ("turntable.scheme=reversing", "turntable.axis=z", "turntable.rate_dps=6.0",
      "turntable.reverse_every_revs=1.0", "turntable.max_accel_dps2=0.0")),
    ("8-position single-axis (z) with reversal", "index8_1",
     ("turntable.scheme=indexing", "turntable.positions=8", "turntable.index_axes=1",
      "turntable.axis=z")),
    ("16-position dual-axis (z, y)", "index16",
     ("turntable.scheme=indexing", "turntable.positions=16", "turntable.axis=z",
      "turntable.inner_axis=y")),
)
"""(label, key, overrides) of each scheme (indexing: 9 deg/s moves, 40 s dwells,
20 deg/s^2 trapezoids, from config/marine.yaml)."""

PRESETS: tuple[tuple[str, str, str], ...] = (
    ("navigation grade (FOG class)", "nav", "fog_navigation_grade.yaml"),
    ("MEMS (ADIS16465-1)", "mems", "adis16465_1.yaml"),
)
"""(label, key, file under presets/)."""

_ZERO3 = "[0.0, 0.0, 0.0]"
_ZERO6 = "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"
_NO_ERRORS = ("imu.accel_bias_mps2=" + _ZERO3, "imu.gyro_scale_factor_ppm=" + _ZERO3,
              "imu.accel_scale_factor_ppm=" + _ZERO3, "imu.gyro_misalignment_ppm=" + _ZERO6,
              "imu.accel_misalignment_ppm=" + _ZERO6, "imu.gyro_arw_dpsh=0.0",
              "imu.accel_vrw_mpsph=0.0", "imu.gyro_bias_instability_dph=0.0",
              "imu.accel_bias_instability_mps2=0.0")


def isolations(nav_grade: Scenario) -> tuple[tuple[str, str, tuple[str, ...]], ...]:
    """(label, key, overrides) of the single-error runs on the navigation-grade preset."""
    gz = nav_grade.imu.gyro_bias_dph[2]
    sf = ", ".join(repr(float(x)) for x in nav_grade.imu.gyro_scale_factor_ppm)
    others = tuple(x for x in _NO_ERRORS if not x.startswith("imu.gyro_scale_factor_ppm"))
    return (
        (f"z (rotation-axis) gyro bias {gz:g} deg/h only", "zbias",
         (*_NO_ERRORS, f"imu.gyro_bias_dph=[0.0, 0.0, {float(gz)!r}]")),
        (f"gyro scale factors [{sf}] ppm only", "gsf",
         (*others, "imu.gyro_bias_dph=" + _ZERO3, f"imu.gyro_scale_factor_ppm=[{sf}]")),
    )


def _base(config_dir: Path, preset: str, hours: float) -> Scenario:
    return load_scenario([config_dir / "marine.yaml", config_dir / "presets" / preset], [
        f"shared.duration_s={hours * 3600.0!r}", f"imu.rate_hz={LONG_RATE_HZ!r}",
        f"turntable.encoder_rate_hz={LONG_RATE_HZ!r}", "nav.output_rate_hz=0.016666666666666666",
        "nav.vertical_channel=fixed"])


def plan(config_dir: Path, hours: float) -> list[tuple[str, str, str, Scenario]]:
    """Every run: (group, scheme key, label, scenario); groups are preset or isolation keys."""
    jobs = []
    nav_base = None
    for _, pkey, pfile in PRESETS:
        base = _base(config_dir, pfile, hours)
        nav_base = base if pkey == "nav" else nav_base
        for label, key, ov in SCHEMES:
            jobs.append((pkey, key, label, base.with_overrides(
                list(ov) if key == "cins" else ["nav.mode=rins", *ov])))
    assert nav_base is not None
    for _, ikey, iov in isolations(nav_base):
        sc0 = nav_base.with_overrides(list(iov))
        for label, key, ov in SCHEMES:
            jobs.append((ikey, key, label, sc0.with_overrides(
                list(ov) if key == "cins" else ["nav.mode=rins", *ov])))
    return jobs


def _at(t_h: np.ndarray, y: np.ndarray, mark_h: float) -> float:
    i = np.flatnonzero(np.isclose(t_h, mark_h, rtol=0.0, atol=1e-9))
    return float(y[i[0]]) if i.size else math.nan


def run_section(config_dir: Path, out: Path, hours: float = DEFAULT_HOURS,
                step: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the long-endurance cases and write ``long_endurance.{csv,md,png}`` into ``out``.

    Returns
    -------
    dict
        ``hours``, ``records`` (one per run), ``wall_s``, ``md`` (the Markdown) and
        ``html`` (the page section).
    """
    t0 = time.perf_counter()
    jobs = plan(config_dir, hours)
    series: dict[str, list[tuple[str, np.ndarray, np.ndarray]]] = {}
    recs = []
    for group, key, label, sc in jobs:
        r = run_offline(sc, open_loop=False)
        e = r.errors
        t_h = (e.t_s - sc.world.epoch_s) / 3600.0
        hz = figures.horizontal(e.position_m)
        head = np.abs(e.attitude_rad[:, 2])
        rec: dict[str, Any] = {"group": group, "scheme": key, "label": label}
        for m in MARKS_H:
            rec[f"horizontal_m_{m:g}h"] = _at(t_h, hz, m)
        rec["horizontal_m_end"] = float(figures.horizontal(r.final.position_m)[-1])
        rec["heading_deg_end"] = math.degrees(abs(float(r.final.attitude_rad[-1, 2])))
        rec["heading_deg_max"] = math.degrees(float(np.max(head)))
        recs.append(rec)
        series.setdefault(group, []).append((label, t_h, hz))
        if step is not None:
            step(f"long: {group} {label}")
    names = {k: v for v, k, _ in PRESETS}
    nav_base = _base(config_dir, PRESETS[0][2], hours)
    names.update({k: v for v, k, _ in isolations(nav_base)})
    md = _markdown(recs, names, hours)
    with (out / "long_endurance.csv").open("w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")  # labels hold commas: quoted where needed
        w.writerow(list(recs[0]))
        w.writerows([x if isinstance(x, str) else f"{x:.6g}" for x in r.values()]
                    for r in recs)
    (out / "long_endurance.md").write_text(md, encoding="utf-8")
    figures.long_figure(series, names, out / "long_endurance.png", hours)
    return {"hours": hours, "records": recs, "wall_s": time.perf_counter() - t0, "md": md,
            "html": _html(md, hours)}


def _fmt(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.3g}"


def _markdown(recs: list[dict[str, Any]], names: dict[str, str], hours: float) -> str:
    lines = [f"Long endurance: the ship of config/marine.yaml, {hours:g} h, vertical channel "
             f"fixed, Earth rotation on, {LONG_RATE_HZ:g} Hz IMU; '-': beyond the run.", ""]
    for group in dict.fromkeys(r["group"] for r in recs):
        lines += [f"### {names[group]}", "",
                  "| scheme | horiz. 1 h [m] | horiz. 24 h [m] | horiz. 72 h [m] | "
                  f"horiz. end ({hours:g} h) [m] | heading end [deg] | heading max [deg] |",
                  "|---|---|---|---|---|---|---|"]
        for r in recs:
            if r["group"] != group:
                continue
            lines.append(f"| {r['label']} | {_fmt(r['horizontal_m_1h'])} | "
                         f"{_fmt(r['horizontal_m_24h'])} | {_fmt(r['horizontal_m_72h'])} | "
                         f"{_fmt(r['horizontal_m_end'])} | {_fmt(r['heading_deg_end'])} | "
                         f"{_fmt(r['heading_deg_max'])} |")
        lines.append("")
    by = {(r["group"], r["scheme"]): r for r in recs}
    z1 = by[("zbias", "index8_1")]["horizontal_m_end"]
    z16 = by[("zbias", "index16")]["horizontal_m_end"]
    zc = by[("zbias", "cins")]["horizontal_m_end"]
    g1 = by[("gsf", "continuous")]["heading_deg_end"]
    g2 = by[("gsf", "reversing")]["heading_deg_end"]
    g16 = by[("gsf", "index16")]["heading_deg_end"]
    gc = by[("gsf", "cins")]["heading_deg_end"]
    lines += [
        "What each scheme cannot modulate (numbers from the single-error runs above):", "",
        f"- Single-axis schemes leave the rotation-axis (z) gyro bias: alone it gives "
        f"{_fmt(z1)} m with the 8-position single-axis scheme against {_fmt(zc)} m for CINS; "
        f"the dual-axis 16-position scheme modulates it ({_fmt(z16)} m).",
        f"- Gyro scale factors couple with the table's own rotation and with the ship's "
        f"turning: heading error at the end {_fmt(g1)} deg (continuous, one direction: "
        f"k Omega acts as a bias), {_fmt(g2)} deg (reversing), {_fmt(g16)} deg "
        f"(16-position), {_fmt(gc)} deg for CINS (the ship's course change times k_z, which "
        "no scheme modulates).", ""]
    return "\n".join(lines)


def _html(md: str, hours: float) -> str:
    parts = ['<h2 id="long">Long endurance: a ship, navigation-grade and MEMS IMUs</h2>',
             "<p>The ship of <code>config/marine.yaml</code> (15 kn, moderate sea, a course "
             f"change every 6 h), {hours:g} h, vertical channel held at sea level "
             "(<code>nav.vertical_channel: fixed</code>), Earth rotation on; each preset as "
             "a CINS and with four schemes; then the navigation-grade preset reduced to one "
             "error to show what each scheme cannot modulate.</p>",
             '<figure><img src="long_endurance.png" alt="long endurance"></figure>']
    parts += html.md_blocks_to_html(md.splitlines()[2:])
    return "\n".join(parts)
