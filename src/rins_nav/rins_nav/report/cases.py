"""Which runs the report makes, and running them.

* the paper's cases (``config/paper/<source>_{cins,rins}.yaml``: one error class each, Earth
  rotation off as in the paper's simulations), :func:`paper_cases`;
* the same cases with Earth rotation on at a chosen latitude, :func:`earth_cases`;
* a sweep of the table rate Omega on the realistic MEMS preset, split into the error that
  rotation induces (gyro scale factor) and the one it modulates (biases across the rotation
  axis), plus the whole preset, :func:`omega_sweep_cases`;
* the rotation schemes side by side on the preset, :func:`scheme_cases`.

Every run goes through the navigation core exactly as ``rins sim`` does
(:func:`rins_nav.core.offline.run_offline`): the world simulation, the full strapdown
mechanization and its errors against the truth, the paper's open-loop view
(:mod:`rins_nav.core.open_loop`) and, where the setting allows (stationary, a fixed or
constant-rate single-axis table), the closed forms (:mod:`rins_nav.core.closed_forms`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rins_nav.core.nav_errors import NavErrors
from rins_nav.core.offline import run_offline
from rins_sim.errors import ConfigError
from rins_sim.world.scenario import Scenario, load_scenario

FloatArray = NDArray[np.float64]

QUANTITY_FIELDS: dict[str, str] = {
    "attitude": "attitude_rad", "velocity": "velocity_mps", "position": "position_m",
}
"""Quantity -> field of :class:`rins_nav.core.nav_errors.NavErrors` and the open-loop result."""

PAPER_SOURCES: tuple[str, ...] = (
    "gyro_bias", "gyro_scale_factor", "gyro_misalignment",
    "accel_bias", "accel_scale_factor", "accel_misalignment",
)
"""Error sources of the paper's cases, one scenario pair each."""

QUICK_DURATION_S = 60.0
"""Duration of the paper cases with ``--quick`` (6 revolutions at 36 deg/s)."""

SWEEP_REVS: tuple[int, ...] = (1, 2, 3, 5, 10, 20, 30, 60, 100, 200, 600)
"""Full sweep: revolutions in the run, so the end is always a whole number of them; over
600 s these are 0.6 .. 360 deg/s."""
QUICK_SWEEP_REVS: tuple[int, ...] = (1, 5, 30, 100)
"""Quick sweep (revolutions in the quick duration)."""

SCHEMES: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("CINS (no rotation)", "cins", ("turntable.scheme=none", "nav.mode=cins")),
    ("continuous", "continuous", ("turntable.scheme=continuous",)),
    ("reversing", "reversing", ("turntable.scheme=reversing",
                                "turntable.reverse_every_revs=1.0")),
    ("2-position", "index2", ("turntable.scheme=indexing", "turntable.positions=2")),
    ("4-position", "index4", ("turntable.scheme=indexing", "turntable.positions=4")),
    ("8-position", "index8", ("turntable.scheme=indexing", "turntable.positions=8",
                              "turntable.inner_axis=z")),
    ("two-axis", "two_axis", ("turntable.scheme=two_axis", "turntable.inner_axis=z",
                              "turntable.inner_rate_dps=9.0")),
    ("continuous about z (vertical)", "continuous_z", ("turntable.scheme=continuous",
                                                       "turntable.axis=z")),
)
"""(label, key, overrides) of the schemes compared on the preset. All at the scenario's
``rate_dps`` (36 deg/s) about x, indexing dwell 10 s; the two-axis inner axis z turns at
9 deg/s (40 s per revolution, so 600 s holds whole revolutions of both axes). The last row
turns about the vertical instead, the axis most of the literature the paper cites uses."""


def repo_root() -> Path:
    """The source tree's root (where ``config/`` is), or the working directory."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config" / "paper").is_dir():
            return parent
    return Path.cwd()


# --- results --------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Run:
    """Errors of one scenario, decimated to the navigation output rate.

    Attributes
    ----------
    key : str
        Short name (file names, lookup).
    label : str
        Human-readable name.
    scenario : Scenario
    t : ndarray, shape (m,)
        Time since the start [s]; ``t[0] = 0``, ``t[-1]`` = the duration.
    full : dict
        Quantity -> full-mechanization error (m, 3) [rad, m/s, m].
    open_loop : dict
        Quantity -> open-loop (paper-view) error (m, 3).
    closed : dict or None
        Quantity -> closed form (m, 3), when the setting has one.
    wall_s : float
        Wall time of the run [s].
    """

    key: str
    label: str
    scenario: Scenario
    t: FloatArray
    full: dict[str, FloatArray]
    open_loop: dict[str, FloatArray]
    closed: dict[str, FloatArray] | None
    wall_s: float

    def view(self, name: str) -> dict[str, FloatArray]:
        """``"open-loop"`` or ``"full mechanization"`` errors."""
        return self.open_loop if name == "open-loop" else self.full


def run_scenario(scenario: Scenario, key: str = "", label: str = "", *,
                 with_open_loop: bool = True) -> Run:
    """Run a scenario through the core (:func:`rins_nav.core.offline.run_offline`).

    The same computation as ``rins sim``: simulation, full mechanization, errors against the
    truth, the open-loop view and, for a paper-like setting, the closed forms, at the
    navigation output rate and at the last sample.

    Parameters
    ----------
    scenario : Scenario
    key, label : str
        Names of the run.
    with_open_loop : bool
        Compute the open-loop view (False leaves it out: ``open_loop`` is empty).

    Returns
    -------
    Run
    """
    t0 = time.perf_counter()
    res = run_offline(scenario, open_loop=with_open_loop)
    epoch = scenario.world.epoch_s
    errs, ol, cf = res.errors, res.open_loop, res.closed_form
    t = res.t_s - epoch
    if res.k.shape[0] == 0 or res.k[-1] != res.n_imu:  # end on the last sample
        errs = _join(errs, res.final)
        ol = None if ol is None or res.open_loop_final is None else _join(
            ol, res.open_loop_final)
        cf = None if cf is None or res.closed_form_final is None else _join(
            cf, res.closed_form_final)
        t = np.append(t, res.final.t_s - epoch)
    full = {q: np.asarray(getattr(errs, f)) for q, f in QUANTITY_FIELDS.items()}
    view = {q: np.asarray(getattr(ol, f)) for q, f in QUANTITY_FIELDS.items()} if (
        with_open_loop) else {}
    closed = None if cf is None else {q: np.asarray(getattr(cf, f)) for q, f in
                                      QUANTITY_FIELDS.items()}
    return Run(key=key, label=label or key, scenario=scenario, t=t, full=full, open_loop=view,
               closed=closed, wall_s=time.perf_counter() - t0)


def _join(a: NavErrors, b: NavErrors) -> NavErrors:
    return NavErrors(np.concatenate([a.t_s, b.t_s]),
                     *(np.concatenate([getattr(a, f), getattr(b, f)]) for f in
                       ("attitude_rad", "velocity_mps", "position_m")))


# --- the report's runs ------------------------------------------------------------------------

@dataclass(frozen=True)
class Job:
    """A run to make: a scenario and where its result goes."""

    group: str
    key: str
    label: str
    scenario: Scenario
    with_open_loop: bool = True


@dataclass(frozen=True)
class Plan:
    """All runs of a report and the settings that chose them."""

    quick: bool
    duration_s: float
    latitude_deg: float
    jobs: tuple[Job, ...]
    sweep_rates_dps: tuple[float, ...] = ()
    notes: dict[str, str] = field(default_factory=dict)


def _load(paths: Sequence[Path], overrides: Sequence[str]) -> Scenario:
    try:
        return load_scenario(list(paths), list(overrides))
    except ConfigError:
        raise
    except OSError as exc:  # pragma: no cover - load_scenario converts these
        raise ConfigError(str(exc)) from None


def paper_cases(config_dir: Path, duration_s: float, earth_on: bool = False,
                latitude_deg: float | None = None) -> list[Job]:
    """The paper's CINS and RINS cases, optionally with Earth rotation on."""
    group = "earth" if earth_on else "paper"
    ov = [f"shared.duration_s={duration_s!r}"]
    if earth_on:
        ov.append("shared.earth_rotation=true")
        if latitude_deg is not None:
            ov.append(f"shared.latitude_deg={float(latitude_deg)!r}")
    jobs = []
    for src in PAPER_SOURCES:
        for mode in ("cins", "rins"):
            path = config_dir / "paper" / f"{src}_{mode}.yaml"
            jobs.append(Job(group, f"{src}_{mode}", f"{src} {mode.upper()}",
                            _load([path], ov)))
    return jobs


def preset_scenario(config_dir: Path, duration_s: float, latitude_deg: float,
                    overrides: Sequence[str] = ()) -> Scenario:
    """The realistic MEMS preset (default scenario + ADIS16465-1), Earth rotation on."""
    paths = [config_dir / "default.yaml", config_dir / "presets" / "adis16465_1.yaml"]
    ov = [f"shared.duration_s={duration_s!r}", "shared.earth_rotation=true",
          f"shared.latitude_deg={float(latitude_deg)!r}", *overrides]
    return _load(paths, ov)


def _only(scenario: Scenario, keep: dict[str, list[float]]) -> list[str]:
    """Overrides that zero every sensor error and noise except ``keep``."""
    imu = scenario.imu
    names = ("gyro_bias_dph", "accel_bias_mps2", "gyro_scale_factor_ppm",
             "accel_scale_factor_ppm", "gyro_misalignment_ppm", "accel_misalignment_ppm")
    ov = []
    for n in names:
        val = keep.get(n, [0.0] * len(getattr(imu, n)))
        ov.append(f"imu.{n}=[{', '.join(repr(float(v)) for v in val)}]")
    for n in ("gyro_arw_dpsh", "accel_vrw_mpsph", "gyro_bias_instability_dph",
              "accel_bias_instability_mps2"):
        ov.append(f"imu.{n}=0.0")
    return ov


def sweep_components(base: Scenario) -> dict[str, tuple[str, list[str]]]:
    """The error sets of the Omega sweep: key -> (label, overrides on the preset).

    ``induced``: the preset's gyro scale factors only (the rotation-axis gyro turns
    ``k_gx Omega`` into an attitude drift that grows with Omega); ``modulated``: the preset's
    gyro and accelerometer biases across the rotation axis only (their residual shrinks as
    1/Omega); ``axis``: the biases along the rotation axis only (not modulated: the floor);
    ``preset``: everything, noise included.
    """
    imu = base.imu
    ax = "xyz".index(base.turntable.axis)
    across = [0.0 if i == ax else 1.0 for i in range(3)]
    d = [v * m for v, m in zip(imu.gyro_bias_dph, across, strict=True)]
    b = [v * m for v, m in zip(imu.accel_bias_mps2, across, strict=True)]
    d_ax = [v * (1.0 - m) for v, m in zip(imu.gyro_bias_dph, across, strict=True)]
    b_ax = [v * (1.0 - m) for v, m in zip(imu.accel_bias_mps2, across, strict=True)]
    return {
        "induced": ("gyro scale factor only (induced by rotation)",
                    _only(base, {"gyro_scale_factor_ppm": list(imu.gyro_scale_factor_ppm)})),
        "modulated": ("biases across the rotation axis only (modulated)",
                      _only(base, {"gyro_bias_dph": d, "accel_bias_mps2": b})),
        "axis": ("biases along the rotation axis only (not modulated)",
                 _only(base, {"gyro_bias_dph": d_ax, "accel_bias_mps2": b_ax})),
        "preset": ("whole preset (all errors and noise)", []),
    }


def omega_sweep_cases(config_dir: Path, duration_s: float, latitude_deg: float,
                      revs: Sequence[int]) -> tuple[list[Job], tuple[float, ...]]:
    """RINS runs of the preset over table rates with a whole number of revolutions."""
    base = preset_scenario(config_dir, duration_s, latitude_deg)
    rates = tuple(360.0 * n / duration_s for n in revs)
    jobs = []
    for comp, (label, ov) in sweep_components(base).items():
        for rate in rates:
            sc = base.with_overrides([*ov, "turntable.scheme=continuous", "nav.mode=rins",
                                      f"turntable.rate_dps={rate!r}"])
            jobs.append(Job("sweep", f"{comp}@{rate:g}", f"{label}, {rate:g} deg/s", sc,
                            with_open_loop=False))
        cins = base.with_overrides([*ov, "turntable.scheme=none", "nav.mode=cins"])
        jobs.append(Job("sweep", f"{comp}@cins", f"{label}, CINS", cins, with_open_loop=False))
    return jobs, rates


def scheme_cases(config_dir: Path, duration_s: float, latitude_deg: float) -> list[Job]:
    """The rotation schemes on the preset (:data:`SCHEMES`)."""
    base = preset_scenario(config_dir, duration_s, latitude_deg)
    jobs = []
    for label, key, ov in SCHEMES:
        sc = base.with_overrides(list(ov) if key == "cins" else ["nav.mode=rins", *ov])
        jobs.append(Job("schemes", key, label, sc, with_open_loop=True))
    return jobs


def make_plan(config_dir: Path, quick: bool, latitude_deg: float = 35.7) -> Plan:
    """Choose the report's runs.

    Parameters
    ----------
    config_dir : Path
        The ``config/`` directory (``paper/``, ``default.yaml``, ``presets/``).
    quick : bool
        Short runs and a coarse sweep (tests); otherwise the paper cases' own 600 s.
    latitude_deg : float
        Latitude of the Earth-on variants and of the preset runs.
    """
    paper_dir = config_dir / "paper"
    if not paper_dir.is_dir():
        raise ConfigError(f"{paper_dir}: no such directory (the paper's cases); pass "
                          "--config DIR")
    duration = QUICK_DURATION_S if quick else load_scenario(
        paper_dir / "gyro_bias_rins.yaml").world.duration_s
    jobs = paper_cases(config_dir, duration)
    jobs += paper_cases(config_dir, duration, earth_on=True, latitude_deg=latitude_deg)
    sweep, rates = omega_sweep_cases(config_dir, duration, latitude_deg,
                                     QUICK_SWEEP_REVS if quick else SWEEP_REVS)
    jobs += sweep
    jobs += scheme_cases(config_dir, duration, latitude_deg)
    return Plan(quick=quick, duration_s=duration, latitude_deg=latitude_deg, jobs=tuple(jobs),
                sweep_rates_dps=rates)


def run_plan(plan: Plan, progress: Callable[[str], None] | None = None
             ) -> dict[str, dict[str, Run]]:
    """Run every job of a plan: ``group -> key -> Run``."""
    out: dict[str, dict[str, Run]] = {}
    for job in plan.jobs:
        run = run_scenario(job.scenario, job.key, job.label, with_open_loop=job.with_open_loop)
        out.setdefault(job.group, {})[job.key] = run
        if progress is not None:
            progress(f"{job.group}: {job.label}")
    return out
