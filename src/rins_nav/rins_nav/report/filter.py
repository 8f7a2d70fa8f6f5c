"""The filter section of ``rins report``: alignment, self-calibration and consistency.

Three experiments with the error-state Kalman filter of the navigation core
(:mod:`rins_nav.core.kalman`), all on a stationary, level body at the report's latitude,
heading 30 deg:

* **Alignment**, MEMS and navigation-grade presets, fixed IMU (CINS) against the table
  turning about z (vertical, carouseling) and about x (horizontal): coarse alignment over
  :data:`ALIGN_S` then :data:`FINE_S` of zero-velocity updates. The heading error after the
  coarse alignment is put beside the closed form of the constant sensor errors
  (:func:`rins_nav.core.kalman.alignment_theory`, with the table-rate part of the scale
  factors and misalignments that acts as a bias on a constant-rate table) and beside the
  gyro white-noise spread ``ARW / (omega_ie cos L sqrt(T))`` (times
  :data:`rins_nav.core.kalman.INERTIAL_GYRO_NOISE` for the inertial-frame method).
* **Self-calibration**: the MEMS biases (its scale factors and misalignments left out: the
  15-state model), zero-velocity updates and 1 Hz position fixes for :data:`SELFCAL_S`;
  CINS against a two-axis RINS: each bias's estimate and standard deviation against the
  true value.
* **Consistency**: :data:`NEES_RUNS` runs of units drawn from a population (turn-on biases
  per run, white noise) with 1 Hz fixes; the mean normalized estimation error squared of the
  15 states against the chi-square 95 % band.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.core.kalman import INERTIAL_GYRO_NOISE, alignment_theory, chi2_band, nees
from rins_nav.core.offline import run_offline
from rins_nav.report import figures, html
from rins_sim.world.earth import WGS84_OMEGA_IE_RPS, normal_gravity_mps2
from rins_sim.world.imu_model import DPH_TO_RPS, DPSH_TO_RPSS, ImuErrorModel
from rins_sim.world.scenario import Scenario, load_scenario
from rins_sim.world.simulate import World
from rins_sim.world.turntable import turntable_from_config

ALIGN_S = 120.0
"""Coarse alignment [s]."""
FINE_S = 300.0
"""Zero-velocity updates after it [s]."""
SELFCAL_S = 900.0
"""Length of the self-calibration runs [s]."""
NEES_RUNS = 24
"""Runs of the consistency check (``quick``: 8)."""

PRESETS = (("MEMS (ADIS16465-1)", "adis16465_1.yaml"),
           ("navigation grade (FOG class)", "fog_navigation_grade.yaml"))
ALIGN_SCHEMES = (
    ("fixed (CINS)", ("nav.mode=cins", "turntable.scheme=none")),
    ("turning about z (carousel), 36 deg/s", ("turntable.axis=z",)),
    ("turning about x (horizontal), 36 deg/s", ("turntable.axis=x",)),
)
SELFCAL_SCHEMES = (
    ("CINS", ("nav.mode=cins", "turntable.scheme=none")),
    ("RINS two-axis (x 36 deg/s, z 18 deg/s)",
     ("turntable.scheme=two_axis", "turntable.inner_rate_dps=18.0")),
)
_Z3 = "[0.0, 0.0, 0.0]"
_Z6 = "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"
_BIASES_ONLY = ("imu.gyro_scale_factor_ppm=" + _Z3, "imu.accel_scale_factor_ppm=" + _Z3,
                "imu.gyro_misalignment_ppm=" + _Z6, "imu.accel_misalignment_ppm=" + _Z6,
                "imu.gyro_bias_instability_dph=0.0", "imu.accel_bias_instability_mps2=0.0")


def _scenario(config_dir: Path, preset: str, latitude_deg: float, items: tuple[str, ...]
              ) -> Scenario:
    return load_scenario([config_dir / "default.yaml", config_dir / "presets" / preset],
                         [f"shared.latitude_deg={latitude_deg!r}", "shared.heading_deg=30.0",
                          "turntable.scheme=continuous", "turntable.rate_dps=36.0",
                          "nav.filter=ekf", *items])


def plan(quick: bool) -> int:
    """Number of runs of the section (for the progress bar)."""
    return len(PRESETS) * len(ALIGN_SCHEMES) + len(SELFCAL_SCHEMES) + (
        8 if quick else NEES_RUNS)


def _effective_gyro_bias_rps(sc: Scenario) -> np.ndarray:
    """Constant gyro bias of a constant-rate table: ``b + (S + M) omega_bs_s`` [rad/s].

    The nominal unit's error model (:class:`rins_sim.world.imu_model.ImuErrorModel`) at the
    table's own rate (a fixed IMU: zero).
    """
    im = sc.imu
    model = ImuErrorModel.from_params(gyro_bias_dph=im.gyro_bias_dph,
                                      gyro_scale_factor_ppm=im.gyro_scale_factor_ppm,
                                      gyro_misalignment_ppm=im.gyro_misalignment_ppm)
    w_bs = (np.zeros(3) if sc.nav.mode == "cins"
            else turntable_from_config(sc.turntable).omega_bs_s(np.array([1.0]))[0])
    return model.gyro_error(w_bs)


def alignment(config_dir: Path, latitude_deg: float, quick: bool,
              step: Callable[[str], None]) -> list[dict[str, Any]]:
    """The alignment runs: heading errors after the coarse and the fine alignment."""
    align_s = 60.0 if quick else ALIGN_S
    fine_s = 60.0 if quick else FINE_S
    recs = []
    lat = math.radians(latitude_deg)
    for plabel, preset in PRESETS:
        for slabel, items in ALIGN_SCHEMES:
            sc = _scenario(config_dir, preset, latitude_deg, (
                f"shared.duration_s={align_s + fine_s!r}", f"nav.align_s={align_s!r}",
                "nav.zupt=align", f"nav.fine_align_s={fine_s!r}", *items))
            r = run_offline(sc, open_loop=False)
            assert r.t_s is not None and r.errors is not None and r.filter_cov is not None
            i = int(np.argmin(np.abs(r.t_s - align_s)))
            world = World.from_scenario(sc)
            t = np.arange(1, int(round(align_s * sc.imu.rate_hz)) + 1) / sc.imu.rate_hz
            cbs = (turntable_from_config(sc.turntable).C_bs(t) if sc.nav.mode == "rins"
                   else np.broadcast_to(np.eye(3), (t.shape[0], 3, 3)))
            theory = alignment_theory(
                world.truth(np.array([align_s])).C_nb[0], cbs, _effective_gyro_bias_rps(sc),
                lat, WGS84_OMEGA_IE_RPS, accel_bias_s_mps2=np.asarray(sc.imu.accel_bias_mps2),
                g_mps2=float(normal_gravity_mps2(lat, sc.world.height_m)),
                window_s=align_s if sc.nav.align_method == "inertial" else 0.0)
            noise = (sc.imu.gyro_arw_dpsh * DPSH_TO_RPSS) / (
                WGS84_OMEGA_IE_RPS * math.cos(lat) * math.sqrt(align_s)) * (
                INERTIAL_GYRO_NOISE if sc.nav.align_method == "inertial" else 1.0)
            recs.append({
                "preset": plabel, "scheme": slabel,
                "coarse_heading_deg": math.degrees(float(r.errors.attitude_rad[i, 2])),
                "theory_heading_deg": math.degrees(theory),
                "noise_sigma_deg": math.degrees(noise),
                "fine_heading_deg": math.degrees(float(r.errors.attitude_rad[-1, 2])),
                "fine_sigma_deg": math.degrees(math.sqrt(r.filter_cov[-1, 2, 2])),
                "tilt_deg": math.degrees(float(np.max(np.abs(r.errors.attitude_rad[-1, :2])))),
            })
            step(f"filter: alignment {plabel} {slabel}")
    return recs


def self_calibration(config_dir: Path, latitude_deg: float, quick: bool,
                     step: Callable[[str], None]) -> tuple[list[dict[str, Any]], dict]:
    """The self-calibration runs: per bias, estimate and sigma against the truth."""
    dur = 300.0 if quick else SELFCAL_S
    recs: list[dict[str, Any]] = []
    series: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    for slabel, items in SELFCAL_SCHEMES:
        sc = _scenario(config_dir, PRESETS[0][1], latitude_deg, (
            f"shared.duration_s={dur!r}", *_BIASES_ONLY, "nav.zupt=always",
            "nav.zupt_sigma_mps=0.001", "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=1.0",
            "nav.output_rate_hz=1.0", *items))
        r = run_offline(sc, open_loop=False)
        f = r.filter_final
        assert f is not None and r.filter_cov is not None and r.t_s is not None
        sig0 = np.sqrt(np.diagonal(r.filter_cov[0], axis1=-2, axis2=-1))[9:15]
        sig = np.sqrt(np.diagonal(r.filter_cov, axis1=-2, axis2=-1))[:, 9:15]
        series[slabel] = (r.t_s, sig / sig0, np.zeros(0))
        for name in f["estimate"]:
            recs.append({"scheme": slabel, "bias": name, "true": f["true_turn_on"][name],
                         "estimate": f["estimate"][name], "sigma": f["sigma"][name]})
        step(f"filter: self-calibration {slabel}")
    return recs, series


def consistency(config_dir: Path, latitude_deg: float, quick: bool,
                step: Callable[[str], None]) -> dict[str, Any]:
    """Mean NEES of the 15 states over an ensemble against the chi-square band."""
    n_runs = 8 if quick else NEES_RUNS
    values = []
    t = np.zeros(0)
    for i in range(n_runs):
        sc = _scenario(config_dir, PRESETS[0][1], latitude_deg, (
            *_BIASES_ONLY, "shared.duration_s=120.0", "imu.rate_hz=100.0",
            "turntable.encoder_rate_hz=100.0", "nav.output_rate_hz=1.0",
            "imu.gyro_bias_dph=" + _Z3, "imu.accel_bias_mps2=" + _Z3,
            "imu.gyro_bias_sigma_dph=[10.0, 10.0, 10.0]",
            "imu.accel_bias_sigma_mps2=[0.01, 0.01, 0.01]",
            "nav.filter_attitude_sigma_deg=[0.0001, 0.0001, 0.0001]",
            "nav.filter_velocity_sigma_mps=0.0001", "nav.filter_position_sigma_m=0.0001",
            "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=0.5", f"imu.run={i}"))
        r = run_offline(sc, open_loop=False)
        f = r.filter_final
        assert f is not None and r.errors is not None and r.filter_est is not None
        assert r.filter_cov is not None and r.t_s is not None
        b = np.array([f["true_turn_on"][k] for k in f["true_turn_on"]])
        b[:3] *= DPH_TO_RPS
        e = np.concatenate([r.errors.attitude_rad, r.errors.velocity_mps, r.errors.position_m,
                            b[None] - r.filter_est], axis=1)
        values.append(nees(e[1:], r.filter_cov[1:]))
        t = r.t_s[1:]
        step(f"filter: consistency run {i}")
    mean = np.mean(values, axis=0)
    lo, hi = chi2_band(15 * n_runs)
    lo, hi = lo / n_runs, hi / n_runs
    inside = float(np.mean((mean >= lo) & (mean <= hi)))
    return {"runs": n_runs, "t_s": t, "mean_nees": mean, "band": (lo, hi), "inside": inside}


def run_section(config_dir: Path, out: Path, latitude_deg: float, quick: bool,
                step: Callable[[str], None]) -> dict[str, Any]:
    """Run the three experiments; write ``filter.md``, ``filter.png``; return the html."""
    t0 = time.perf_counter()
    al = alignment(config_dir, latitude_deg, quick, step)
    sc_recs, series = self_calibration(config_dir, latitude_deg, quick, step)
    cons = consistency(config_dir, latitude_deg, quick, step)
    md = _markdown(al, sc_recs, cons, latitude_deg)
    (out / "filter.md").write_text(md, encoding="utf-8")
    figures.filter_figure(series, cons, out / "filter.png")
    return {"alignment": al, "self_calibration": sc_recs,
            "consistency": {"runs": cons["runs"], "inside": cons["inside"],
                            "band": list(cons["band"])},
            "wall_s": time.perf_counter() - t0, "md": md, "html": _html(md)}


def _f(x: float, nd: int = 3) -> str:
    return f"{x:.{nd}g}"


def _markdown(al: list[dict[str, Any]], sc: list[dict[str, Any]], cons: dict[str, Any],
              latitude_deg: float) -> str:
    lines = [f"Filter: a stationary, level body at {latitude_deg:g} deg latitude, heading "
             "30 deg.", "", "### Alignment: heading error [deg]", "",
             "| preset | IMU | coarse | closed form (constant errors) | gyro-noise sigma | "
             "after fine alignment | filter sigma | tilt after [deg] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in al:
        lines.append(f"| {r['preset']} | {r['scheme']} | {_f(r['coarse_heading_deg'])} | "
                     f"{_f(r['theory_heading_deg'])} | {_f(r['noise_sigma_deg'])} | "
                     f"{_f(r['fine_heading_deg'])} | {_f(r['fine_sigma_deg'])} | "
                     f"{_f(r['tilt_deg'])} |")
    lines += ["", "### Self-calibration (MEMS biases; zero velocity and 1 Hz fixes)", "",
              "| IMU | bias | true | estimate | sigma |", "|---|---|---|---|---|"]
    for r in sc:
        lines.append(f"| {r['scheme']} | {r['bias']} | {_f(r['true'])} | "
                     f"{_f(r['estimate'])} | {_f(r['sigma'])} |")
    lo, hi = cons["band"]
    lines += ["", f"- Consistency: over {cons['runs']} runs of drawn units, the mean NEES of "
              f"the 15 states is inside the chi-square 95 % band [{lo:.2f}, {hi:.2f}] for "
              f"{100.0 * cons['inside']:.0f} % of the epochs (target: 90 %).", ""]
    return "\n".join(lines)


def _html(md: str) -> str:
    parts = ['<h2 id="filter">The navigation filter: alignment, self-calibration, '
             'consistency</h2>',
             "<p>The error-state Kalman filter of the navigation core "
             "(<code>nav.filter: ekf</code>, docs/filter.md): the heading after a coarse "
             "alignment against its closed form, fixed against turning; which biases the "
             "filter can estimate on a stationary base without and with rotation; and its "
             "covariance against the ensemble of its errors.</p>",
             '<figure><img src="filter.png" alt="filter"></figure>']
    parts += html.md_blocks_to_html(md.splitlines()[2:])
    return "\n".join(parts)
