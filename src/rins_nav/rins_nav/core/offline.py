"""Offline runs: a scenario through the core without DDS, and the files of ``rins sim``.

:func:`run_offline` is the reference computation of rins (``rins sim``,
:mod:`rins_nav.verbs.sim`, writes its ``summary.json`` and ``errors.csv``); the live nodes'
tests, bag replay, the report and campaigns reuse it.

What a run does (the reference that every other path must reproduce):

1. The IMU samples come from :class:`rins_sim.world.simulate.ImuStream` (mean rates over each
   interval), the encoder readings from :class:`rins_sim.world.simulate.EncoderStream` at
   ``turntable.encoder_rate_hz``; the encoder angles and rates are interpolated linearly to
   the IMU stamps (:func:`rins_nav.core.mechanization.interpolate_encoder`).
2. The time base of the navigation is the time since the scenario start, ``k dt`` with
   ``dt = 1 / imu.rate_hz`` exactly as the world computes it (a replay must rebuild it from
   ``k = round((stamp - epoch) * rate)``), so that ``increment = mean * h`` has full precision.
3. A :class:`~rins_nav.core.mechanization.Navigator` (``nav.mode``: ``cins`` with ``C_bs = I``, or
   ``rins`` with the encoder) starts from the true state and integrates everything in chunks
   (chunk-invariant, so the chunk size does not matter).
4. Errors against the truth (:mod:`rins_nav.core.nav_errors`) at the output stamps, every
   ``imu.rate_hz / nav.output_rate_hz`` samples from ``k = 0``, and at the last sample.
5. The open-loop (paper) view (:mod:`rins_nav.core.open_loop`) at the same stamps, and, for a
   paper case (stationary body, IMU fixed or turning at a constant rate about one axis), the
   closed forms of :mod:`rins_nav.core.closed_forms` summed over every error term.

Floats in ``errors.csv`` are written with ``repr`` (shortest round-trip), so two runs can be
compared to the last digit.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

import rins_nav
from rins_nav.core import closed_forms
from rins_nav.core.kalman import filter_columns, filter_summary, filter_table
from rins_nav.core.mechanization import TableMemo
from rins_nav.core.nav_errors import NavErrors
from rins_nav.core.open_loop import OpenLoop
from rins_nav.core.stream import (
    Rows,
    StreamConfig,
    StreamNavigator,
    check_scenario,
    nav_earth_model,
    output_rows,
)
from rins_nav.core.stream import output_indices as stream_output_indices
from rins_sim.errors import ConfigError
from rins_sim.world import earth, frames
from rins_sim.world.imu_model import draw_unit
from rins_sim.world.scenario import SECTIONS, Scenario
from rins_sim.world.simulate import EncoderStream, ImuStream, World

FloatArray = NDArray[np.float64]

CSV_HEADER = ("t_s,att_err_n_rad,att_err_e_rad,att_err_d_rad,vel_err_n_mps,vel_err_e_mps,"
              "vel_err_d_mps,pos_err_n_m,pos_err_e_m,pos_err_d_m")
"""Header line of ``errors.csv``."""

SUMMARY_FILE = "summary.json"
ERRORS_FILE = "errors.csv"
FILTER_FILE = "filter.csv"
CHUNK = 20000
"""IMU samples per processing chunk (results do not depend on it)."""

_KEYS = (("attitude_error_rad", "attitude_rad"), ("velocity_error_mps", "velocity_mps"),
         ("position_error_m", "position_m"))


# ---------------------------------------------------------------------------------------------
# result


@dataclass(frozen=True, eq=False)
class OfflineResult:
    """Everything :func:`run_offline` computes.

    Attributes
    ----------
    scenario : Scenario
    scenario_path : str or None
        The parameter file, when the scenario came from one.
    overrides : tuple of str
        ``section.name=value`` items applied on top of the file.
    mode : str
        ``nav.mode`` (``cins`` or ``rins``).
    k : ndarray of int64, shape (m,)
        IMU sample index of each output row (``0`` = the initial state).
    t_s : ndarray, shape (m,)
        Output stamps ``epoch_s + k dt`` [s].
    errors : NavErrors or None
        Full-mechanization errors at the output rows (None when the rows were not kept:
        they went to ``on_rows`` as they were computed).
    open_loop : NavErrors or None
        Open-loop (paper-view) errors at the output rows (None when not computed).
    closed_form : NavErrors or None
        Closed-form errors at the output rows, for a paper case (deterministic errors only).
    final : NavErrors
        Full-mechanization errors at the last IMU sample (one row).
    open_loop_final : NavErrors or None
        The open-loop errors there.
    closed_form_final : NavErrors or None
    closed_form_cases : tuple of str
        The closed-form cases (:data:`rins_nav.core.closed_forms.CASES`) with non-zero errors.
    n_imu : int
        IMU samples integrated.
    n_encoder : int
        Encoder readings used (0 for a CINS).
    nav_final : dict
        Final navigation state: ``C_nb``, ``v_n``, ``lat_rad``, ``lon_rad``, ``h_m``.
    n_rows : int
        Output rows.
    max_abs : dict
        Largest absolute error of each quantity over the output rows (summary keys).
    timing_s : dict
        Seconds spent generating, navigating, in the open loop, and in total.
    filter_final : dict or None
        The filter at the last sample (``nav.filter: ekf``;
        :func:`rins_nav.core.kalman.filter_summary`).
    filter_est, filter_cov : ndarray or None
        The filter's sensor-error estimates, shape (m, n_states - 9), and covariance, shape
        (m, n_states, n_states), at the output rows (SI; when the rows were kept).
    """

    scenario: Scenario
    scenario_path: str | None
    overrides: tuple[str, ...]
    mode: str
    k: NDArray[np.int64] | None
    t_s: FloatArray | None
    errors: NavErrors | None
    open_loop: NavErrors | None
    closed_form: NavErrors | None
    final: NavErrors
    open_loop_final: NavErrors | None
    closed_form_final: NavErrors | None
    closed_form_cases: tuple[str, ...]
    n_imu: int
    n_encoder: int
    nav_final: dict[str, Any]
    n_rows: int = 0
    max_abs: dict[str, list[float]] = field(default_factory=dict)
    timing_s: dict[str, float] = field(default_factory=dict)
    filter_final: dict[str, Any] | None = None
    filter_est: FloatArray | None = None
    filter_cov: FloatArray | None = None

    def summary(self) -> dict[str, Any]:
        """The content of ``summary.json`` (plain JSON types)."""
        sc = self.scenario
        tt = sc.turntable

        def row(e: NavErrors) -> dict[str, Any]:
            return {key: [float(x) for x in getattr(e, attr)[-1]] for key, attr in _KEYS}

        out: dict[str, Any] = {
            "rins_version": rins_nav.__version__,
            "scenario": self.scenario_path,
            "overrides": list(self.overrides),
            "mode": self.mode,
            "duration_s": float(sc.world.duration_s),
            "epoch_s": float(sc.world.epoch_s),
            "imu_rate_hz": float(sc.imu.rate_hz),
            "output_rate_hz": float(sc.nav.output_rate_hz),
            "samples": {"imu": self.n_imu, "encoder": self.n_encoder,
                        "output_rows": int(self.n_rows)},
            "world": {"trajectory": sc.world.trajectory,
                      "earth_rotation": bool(sc.world.earth_rotation),
                      "latitude_deg": float(sc.world.latitude_deg)},
            "turntable": {"scheme": tt.scheme, "axis": tt.axis, "rate_dps": float(tt.rate_dps),
                          "inner_axis": tt.inner_axis,
                          "inner_rate_dps": float(tt.inner_rate_dps)},
            "nav": {"coning_correction": bool(sc.nav.coning_correction),
                    "sculling_correction": bool(sc.nav.sculling_correction),
                    "earth_rotation": bool(nav_earth_model(sc).rotation)},
            "final": {"t_s": float(self.final.t_s[-1]), **row(self.final)},
            "open_loop": None if self.open_loop_final is None else {
                "t_s": float(self.open_loop_final.t_s[-1]), **row(self.open_loop_final)},
            "closed_form": None,
            "max_abs": self.max_abs,
            "nav_final": {k: (v.tolist() if isinstance(v, np.ndarray) else float(v))
                          for k, v in self.nav_final.items()},
            "timing_s": {k: float(v) for k, v in self.timing_s.items()},
            "parameters": {s: sc.values(s) for s in SECTIONS},
        }
        if self.filter_final is not None:
            out["filter"] = self.filter_final
        if self.closed_form_final is not None:
            out["closed_form"] = {
                "t_s": float(self.closed_form_final.t_s[-1]),
                **row(self.closed_form_final),
                "cases": list(self.closed_form_cases),
                "kind": "open-loop integrals of the deterministic sensor errors ([derived] "
                        "forms of the paper's section 3, summed over the error terms)",
            }
        return out

    def csv_rows(self) -> list[str]:
        """The lines of ``errors.csv``, header first (floats by ``repr``).

        Raises
        ------
        ValueError
            When the rows were not kept (they were written as they were computed).
        """
        if self.errors is None:
            raise ValueError("the output rows were not kept")
        return [CSV_HEADER, *csv_lines(self.errors)]

    def write(self, out_dir: str | Path, extra: dict[str, Any] | None = None
              ) -> tuple[Path, Path]:
        """Write ``summary.json`` and ``errors.csv`` into ``out_dir`` (created if needed).

        ``extra`` entries are added to the summary (e.g. the ``source`` of a bag replay).
        A result whose rows were not kept writes the summary only (its ``errors.csv`` was
        written as the rows were computed, :class:`ErrorsCsv`).

        Raises
        ------
        ConfigError
            If the directory cannot be created or written.
        """
        d = Path(out_dir)
        try:
            d.mkdir(parents=True, exist_ok=True)
            p_sum = d / SUMMARY_FILE
            p_csv = d / ERRORS_FILE
            summary = {**self.summary(), **(extra or {})}
            p_sum.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
            if self.errors is not None:
                p_csv.write_text("\n".join(self.csv_rows()) + "\n", encoding="utf-8")
            if self.filter_est is not None and self.filter_cov is not None \
                    and self.t_s is not None:
                lines = [",".join(filter_columns(self.filter_cov.shape[-1])),
                         *filter_csv_lines(self.t_s, self.filter_est, self.filter_cov)]
                (d / FILTER_FILE).write_text("\n".join(lines) + "\n", encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"--out {d}: cannot write the results: {exc.strerror or exc}"
                              ) from None
        return p_sum, p_csv


def csv_lines(e: NavErrors) -> list[str]:
    """Lines of ``errors.csv`` for some rows (floats by ``repr``, shortest round trip)."""
    data = np.concatenate([e.t_s[:, None], e.attitude_rad, e.velocity_mps, e.position_m],
                          axis=1) + 0.0  # + 0.0 turns -0.0 into 0.0
    return [",".join(map(repr, r)) for r in data.tolist()]


def filter_csv_lines(t_s: FloatArray, est: FloatArray, cov: FloatArray) -> list[str]:
    """Lines of ``filter.csv`` for some rows (:func:`rins_nav.core.kalman.filter_table`)."""
    data = filter_table(t_s, est, cov) + 0.0  # + 0.0 turns -0.0 into 0.0
    return [",".join(map(repr, r)) for r in data.tolist()]


class CsvFile:
    """A CSV file written block by block as the rows are computed (constant memory).

    Parameters
    ----------
    path : Path
        Created (or replaced) with its header line at once.
    header : str
        The header line.

    Raises
    ------
    ConfigError
        If the file cannot be written.
    """

    def __init__(self, path: str | Path, header: str) -> None:
        self.path = Path(path)
        try:
            self._f = self.path.open("w", encoding="utf-8")
            self._f.write(header + "\n")
        except OSError as exc:
            raise ConfigError(f"--out {self.path.parent}: cannot write {self.path.name}: "
                              f"{exc.strerror or exc}") from None

    def write_lines(self, lines: list[str]) -> None:
        """Append lines."""
        if lines:
            self._f.write("\n".join(lines) + "\n")

    def close(self) -> None:
        """Flush and close the file."""
        self._f.close()


class ErrorsCsv(CsvFile):
    """``errors.csv`` written as the rows are computed (:func:`csv_lines`)."""

    def __init__(self, path: str | Path) -> None:
        super().__init__(path, CSV_HEADER)

    def write(self, e: NavErrors) -> None:
        """Append rows."""
        self.write_lines(csv_lines(e))


class FilterCsv(CsvFile):
    """``filter.csv``: the filter's estimates and standard deviations at the output rows.

    Columns: :func:`rins_nav.core.kalman.filter_columns` (display units: deg/h, m/s^2, ppm
    for the sensor errors; rad, m/s, m for the navigation states' sigmas).
    """

    def __init__(self, path: str | Path, n_states: int) -> None:
        super().__init__(path, ",".join(filter_columns(n_states)))

    def write(self, rows: Rows) -> None:
        """Append the rows' filter values (rows without a filter are skipped)."""
        if rows.filter_est is None or rows.filter_cov is None or not len(rows):
            return
        self.write_lines(filter_csv_lines(rows.t_s, rows.filter_est, rows.filter_cov))


# ---------------------------------------------------------------------------------------------
# the computation


def output_indices(scenario: Scenario) -> NDArray[np.int64]:
    """IMU sample indices of the output rows: ``round(j rate_hz / output_rate_hz)``, j >= 0."""
    return stream_output_indices(scenario.n_imu_samples, scenario.imu.rate_hz,
                                 scenario.nav.output_rate_hz)


def check_offline(scenario: Scenario) -> None:
    """Refuse scenarios an offline run (``rins sim``, replay, report) cannot navigate.

    An offline run navigates the simulated (or recorded) sample grid with the IMU and table
    of the scenario's own sections, so ``nav.time_base`` must be ``grid`` and
    ``nav.config_source`` ``peers`` (the other values are for the live node on hardware
    topics); and :func:`rins_nav.core.stream.check_scenario`.

    Raises
    ------
    ConfigError
    """
    check_scenario(scenario)
    nav = scenario.nav
    if nav.time_base != "grid":
        raise ConfigError(f"nav.time_base: {nav.time_base!r} is for a navigation node on "
                          "hardware topics; an offline run navigates the scenario's sample "
                          "grid: use 'grid'")
    if nav.config_source != "peers":
        raise ConfigError(f"nav.config_source: {nav.config_source!r} is for a navigation node "
                          "on hardware topics; an offline run navigates the IMU and table of "
                          "the scenario's own sections: use 'peers'")


def is_paper_case(scenario: Scenario) -> bool:
    """True for a paper-like setting: stationary body, IMU fixed or turning about one axis.

    Such a run has closed forms (:func:`paper_case`); ``rins sim`` and ``rins replay
    --offline`` compute the open-loop view beside them by default only there
    (:func:`wants_open_loop`).
    """
    return (scenario.world.trajectory == "stationary"
            and scenario.turntable.scheme in ("none", "continuous"))


def wants_open_loop(scenario: Scenario, asked: bool = False) -> bool:
    """Whether a verb computes the paper's open-loop view: when asked, or for a paper case.

    The open-loop view is a second propagation over the same samples (about as costly as
    generating them); elsewhere (moving bodies, indexing tables, long runs) nothing in the
    summary compares it with a closed form, so it is left out unless asked for.
    """
    return asked or is_paper_case(scenario)


def paper_case(scenario: Scenario, world: World) -> dict[str, Any] | None:
    """Closed-form setting of a paper case, or None (not stationary / not one constant axis)."""
    sc = scenario
    tt = sc.turntable
    if not is_paper_case(sc):
        return None
    lat = math.radians(sc.world.latitude_deg)
    C_n0 = frames.rot_z(math.radians(sc.world.heading_deg)) @ frames.rot_axis(
        tt.axis, math.radians(tt.start_angle_deg))
    return {
        "rate_rps": math.radians(tt.rate_dps) if tt.scheme == "continuous" else 0.0,
        "axis": tt.axis, "C_n0": C_n0,
        "omega_ib_n": earth.omega_ie_n(lat, world.body.earth_model.omega_ie_rps),
        "f_n": -earth.gravity_n(lat, sc.world.height_m),
    }


def active_cases(world: World) -> tuple[str, ...]:
    """The closed-form cases with a non-zero error coefficient in the world's IMU."""
    e = world.errors
    diag = np.eye(3, dtype=bool)
    tests = {
        "gyro_bias_attitude": np.any(e.gyro_bias_rps != 0.0),
        "accel_bias_velocity": np.any(e.accel_bias_mps2 != 0.0),
        "accel_bias_position": np.any(e.accel_bias_mps2 != 0.0),
        "gyro_scale_factor_attitude": np.any(e.gyro_matrix[diag] != 0.0),
        "accel_scale_factor_velocity": np.any(e.accel_matrix[diag] != 0.0),
        "accel_scale_factor_position": np.any(e.accel_matrix[diag] != 0.0),
        "gyro_misalignment_attitude": np.any(e.gyro_matrix[~diag] != 0.0),
        "accel_misalignment_velocity": np.any(e.accel_matrix[~diag] != 0.0),
        "accel_misalignment_position": np.any(e.accel_matrix[~diag] != 0.0),
    }
    return tuple(k for k, v in tests.items() if v)


def closed_form_errors(case: dict[str, Any], world: World, t_rel: FloatArray,
                       t_abs: FloatArray) -> NavErrors:
    """Closed-form errors of a :func:`paper_case` setting at times since the start ``t_rel``."""
    e = world.errors
    r = closed_forms.imu_error_integrals(
        t_rel, gyro_bias=e.gyro_bias_rps, gyro_matrix=e.gyro_matrix,
        accel_bias=e.accel_bias_mps2, accel_matrix=e.accel_matrix, **case)
    return NavErrors(t_abs, r["attitude_rad"], r["velocity_mps"], r["position_m"])


def closed_form_rows(scenario: Scenario, t_s: FloatArray) -> NavErrors | None:
    """The closed-form errors of a paper case at stamps ``t_s`` [s], or None elsewhere.

    What :func:`navigate` keeps as ``closed_form`` with its rows, for a run that kept none
    (``rins sim`` writes its rows as they come): the same world, at any stamps (e.g. the
    rows a figure draws). ``t_s`` are stamps ``epoch_s + t`` as in ``errors.csv``.
    """
    if not is_paper_case(scenario):
        return None
    world = World.from_scenario(scenario)
    case = paper_case(scenario, world)
    assert case is not None
    t = np.asarray(t_s, dtype=float)
    return closed_form_errors(case, world, t - scenario.world.epoch_s, t)


class EncoderSource(Protocol):
    """Where the encoder readings of a run come from, in order (simulation or a bag)."""

    def until(self, t_rel_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The readings not given yet up to the first one after ``t_rel_s`` (all at the end).

        Returns times since the start ``j * dt_enc`` [s] (shape (m,)), angles [rad] and
        rates [rad/s] (shape (m, n_axes)) as published (wrapped or not).
        """
        ...


@dataclass
class ArrayEncoder:
    """Encoder readings held in memory (e.g. read from a bag), given out in order.

    Attributes
    ----------
    t_rel_s : ndarray, shape (m,)
        Times since the scenario start ``j * dt_enc`` [s].
    angles_rad, rates_rps : ndarray, shape (m, n_axes)
        As published.
    """

    t_rel_s: FloatArray
    angles_rad: FloatArray
    rates_rps: FloatArray
    _next: int = 0

    @property
    def n(self) -> int:
        """Number of readings."""
        return int(self.t_rel_s.shape[0])

    def until(self, t_rel_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """See :class:`EncoderSource`."""
        end = min(self.n, int(np.searchsorted(self.t_rel_s, t_rel_s, side="right")) + 1)
        sl = slice(self._next, max(self._next, end))
        self._next = max(self._next, end)
        return self.t_rel_s[sl], self.angles_rad[sl], self.rates_rps[sl]


class SimEncoder:
    """The world's encoder readings, generated chunk by chunk as the navigation needs them."""

    def __init__(self, scenario: Scenario, world: World) -> None:
        self.stream = EncoderStream(scenario, None, world)
        self.n = self.stream.n_total

    def until(self, t_rel_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """See :class:`EncoderSource`."""
        es = self.stream
        end = min(self.n, int(math.floor(t_rel_s / es.dt_s + 1e-9)) + 2)
        m = max(0, end - es.j)
        j0 = es.j
        r = es.next(m)
        return np.arange(j0, j0 + m, dtype=np.int64) * es.dt_s, r.angles_rad, r.rates_rps


class SampleSource(Protocol):
    """Where the IMU samples of a run come from, chunk by chunk (simulation or a bag).

    ``next(m)`` returns an object with the attributes ``k`` (sample indices, shape (m,)),
    ``omega_is_s`` and ``f_s`` (measured, shape (m, 3)) and ``omega_true_s`` and ``f_true_s``
    (error-free, for the open-loop view), in the units of
    :class:`rins_sim.world.imu_model.ImuSamples`.
    """

    def next(self, m: int) -> Any:
        """The next ``m`` samples."""
        ...


class Prefetch:
    """A sample source read one chunk ahead by a background thread (same calls, same order).

    While the navigator integrates chunk ``i``, the thread generates chunk ``i + 1``; the
    compiled kernels release the GIL, so on two cores generation and navigation overlap.
    The chunk sizes are those :func:`navigate` asks for (``chunk``, the last one shorter),
    so the source sees exactly the calls it would see without the thread.

    Parameters
    ----------
    source : SampleSource
    n, chunk : int
        Samples in all and per chunk.
    """

    def __init__(self, source: SampleSource, n: int, chunk: int) -> None:
        self._source = source
        self._n, self._chunk, self._asked = n, chunk, 0  # no list of every chunk's size
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rins-samples")
        self._next: Future[Any] | None = None
        self._submit()

    def _submit(self) -> None:
        m = min(self._chunk, self._n - self._asked)
        self._asked += max(m, 0)
        self._next = self._pool.submit(self._source.next, m) if m > 0 else None

    def next(self, m: int) -> Any:
        """The next chunk (``m`` must be the size :func:`navigate` asks for)."""
        assert self._next is not None
        out = self._next.result()
        if out.k.shape[0] != m:  # pragma: no cover - programming error of a caller
            raise ValueError(f"prefetched {out.k.shape[0]} samples, asked for {m}")
        self._submit()
        return out

    def close(self) -> None:
        """Stop the thread (a chunk under way is finished and dropped)."""
        self._pool.shutdown(wait=True, cancel_futures=True)


ProgressFn = Callable[[int, int], None]
"""A progress callback ``(done, total)``."""

TruthAt = Callable[[NDArray[np.int64]], tuple[FloatArray, FloatArray, FloatArray,
                                                FloatArray, FloatArray]]
"""Truth ``(C_nb, v_n, lat_rad, lon_rad, h_m)`` at sample indices ``k`` (shape (r,))."""


def navigate(scenario: Scenario, world: World, n: int, source: SampleSource,
             encoder: EncoderSource | None, truth_at: TruthAt, *,
             scenario_path: str | None = None, overrides: tuple[str, ...] = (),
             chunk: int = CHUNK, progress: ProgressFn | None = None,
             timing_s: dict[str, float] | None = None, open_loop: bool = True,
             keep_rows: bool = True, on_rows: Callable[[NavErrors], None] | None = None,
             on_filter: Callable[[Rows], None] | None = None,
             on_open_loop: Callable[[NavErrors], None] | None = None,
             sensor_truth: dict[str, Any] | None = None,
             prefetch: bool = False, table_memo: TableMemo | None = None) -> OfflineResult:
    """Navigate ``n`` IMU samples and compare them with the truth and the paper's views.

    The samples and encoder readings are pushed, chunk by chunk and in order, into the
    streaming navigator (:class:`rins_nav.core.stream.StreamNavigator`) that the live node
    feeds message by message; :func:`run_offline` gives it the simulation, bag replay
    (:func:`rins_nav.bag.renav.renavigate`) the recorded streams.

    Parameters
    ----------
    scenario : Scenario
    world : World
        The scenario's world (open-loop view, closed forms).
    n : int
        Number of IMU samples (``k = 1 .. n``; the scenario's ``n_imu_samples``).
    source : SampleSource
        The samples, in order.
    encoder : EncoderSource or None
        The encoder readings (``rins`` only).
    truth_at : callable
        The truth at sample indices, for the errors.
    scenario_path, overrides
        Recorded in the result.
    chunk : int
        IMU samples per push (the result does not depend on it).
    progress : callable, optional
        Called as ``progress(done, n)`` after each chunk.
    timing_s : dict, optional
        Times already spent, added to the result's.
    open_loop : bool
        Compute the paper's open-loop view (about half the time of a run); False leaves
        ``open_loop`` and ``open_loop_final`` None.
    keep_rows : bool
        Keep every output row in the result; False keeps the last sample and the summary
        statistics only, so memory does not grow with the duration.
    on_rows : callable, optional
        Called with the errors of each block of output rows as they are computed (e.g.
        :meth:`ErrorsCsv.write`).
    on_filter : callable, optional
        Called with each block of output rows (their filter estimates and covariance; e.g.
        :meth:`FilterCsv.write`) when the navigation has a filter.
    on_open_loop : callable, optional
        Called with the open-loop errors of each block of output rows, beside ``on_rows``,
        when the open loop is computed (e.g. a figure's rows).
    sensor_truth : dict, optional
        The run's turn-on sensor errors (:func:`rins_sim.world.imu_model.draw_unit`), put
        beside the filter's estimates in the summary.
    prefetch : bool
        Read ``source`` one chunk ahead in a background thread (:class:`Prefetch`; the
        result does not depend on it). The caller makes ``source``, ``world`` and
        ``truth_at`` safe to share (e.g. :meth:`BodyMotion.prepare`).
    table_memo : TableMemo, optional
        The table's part of the increments shared by runs on the same table
        (:class:`rins_nav.core.mechanization.TableMemo`; the result does not depend on it).

    Returns
    -------
    OfflineResult
    """
    ahead = Prefetch(source, n, chunk) if prefetch and n > 0 else None
    try:
        return _navigate(scenario, world, n, source if ahead is None else ahead, encoder,
                         truth_at, scenario_path=scenario_path, overrides=overrides,
                         chunk=chunk, progress=progress, timing_s=timing_s,
                         open_loop=open_loop, keep_rows=keep_rows, on_rows=on_rows,
                         on_filter=on_filter, on_open_loop=on_open_loop,
                         sensor_truth=sensor_truth, table_memo=table_memo)
    finally:
        if ahead is not None:
            ahead.close()


def _navigate(scenario: Scenario, world: World, n: int, source: SampleSource,
              encoder: EncoderSource | None, truth_at: TruthAt, *,
              scenario_path: str | None, overrides: tuple[str, ...], chunk: int,
              progress: ProgressFn | None, timing_s: dict[str, float] | None,
              open_loop: bool, keep_rows: bool,
              on_rows: Callable[[NavErrors], None] | None,
              on_filter: Callable[[Rows], None] | None,
              sensor_truth: dict[str, Any] | None,
              on_open_loop: Callable[[NavErrors], None] | None = None,
              table_memo: TableMemo | None = None) -> OfflineResult:
    """:func:`navigate` without the prefetching."""
    t_start = time.perf_counter()
    sc = scenario
    check_offline(sc)
    cfg = StreamConfig.from_scenario(sc, world)
    if cfg.n_imu != n:  # pragma: no cover - the callers cut the scenario to the samples
        raise ValueError(f"{n} samples for a scenario of {cfg.n_imu}")
    if cfg.rins and encoder is None:  # pragma: no cover - programming error of a caller
        raise ValueError("rins navigation needs the encoder readings")
    dt = 1.0 / cfg.imu_rate_hz
    core = StreamNavigator(cfg, truth_at=truth_at, table_memo=table_memo)
    olp = OpenLoop(world) if open_loop else None
    step = sc.imu.rate_hz / sc.nav.output_rate_hz  # rows by block: no list of the run's rows
    timing = {"generation": 0.0, "navigation": 0.0, "open_loop": 0.0}
    for key, value in (timing_s or {}).items():
        timing[key] = timing.get(key, 0.0) + value
    kept: list[Rows] = []
    kept_ol: list[FloatArray] = []
    last: list[Any] = []  # (row, open-loop row) of the last sample
    n_rows = 0
    max_abs = np.zeros((3, 3))

    def rows_done(block: Rows, ol: FloatArray | None) -> None:
        nonlocal n_rows
        is_out = output_rows(block.key, n, step)
        err = block.errors
        assert err is not None
        out = err.at(is_out)
        if on_filter is not None and block.filter_est is not None and np.any(is_out):
            on_filter(block.at(is_out))
        if len(out):
            n_rows += len(out)
            for i, (_, attr) in enumerate(_KEYS):
                max_abs[i] = np.maximum(max_abs[i], np.max(np.abs(getattr(out, attr)), axis=0))
            if on_rows is not None:
                on_rows(out)
            if on_open_loop is not None and ol is not None:
                o = ol[is_out]
                on_open_loop(NavErrors(out.t_s, o[:, 0], o[:, 1], o[:, 2]))
        if keep_rows:
            kept.append(block)
            if ol is not None:
                kept_ol.append(ol)
        if block.key[-1] == n:
            last[:] = [block.at(slice(-1, None)), None if ol is None else ol[-1:]]

    def push_encoder(t_rel: float) -> None:
        if cfg.rins and encoder is not None:
            core.push_encoder_block(*encoder.until(t_rel))

    push_encoder(0.0)
    core.poll()
    done = 0
    if progress is not None:
        progress(0, n)
    while True:
        for block in core.take_errors():  # the initial row has no open-loop error
            rows_done(block, None if olp is None else np.zeros((len(block), 3, 3)))
        if done >= n:
            break
        m = min(chunk, n - done)
        t0 = time.perf_counter()
        samples = source.next(m)
        push_encoder(float(samples.k[-1]) * dt)
        t1 = time.perf_counter()
        core.push_imu_block(samples.k, samples.omega_is_s, samples.f_s)
        core.poll()
        t2 = time.perf_counter()
        if olp is not None:
            a_ol, v_ol, p_ol = olp.next(m, samples)
        t3 = time.perf_counter()
        for block in core.take_errors():
            ol = None
            if olp is not None:
                loc = block.key - done - 1
                ol = np.stack([a_ol[loc], v_ol[loc], p_ol[loc]], axis=1)
            rows_done(block, ol)
        timing["generation"] += t1 - t0
        timing["navigation"] += t2 - t1
        timing["open_loop"] += t3 - t2
        done += m
        if progress is not None:
            progress(done, n)
    if not core.done or not last:  # pragma: no cover - the blocks cover every sample
        raise RuntimeError(f"navigation stopped at sample {core.last_key} of {n}")
    case = paper_case(sc, world)
    fin_row, fin_ol = last
    assert fin_row.errors is not None
    final = fin_row.errors
    ol_final = None if fin_ol is None else NavErrors(final.t_s, fin_ol[:, 0], fin_ol[:, 1],
                                                      fin_ol[:, 2])
    cf_final = None if case is None else closed_form_errors(case, world, fin_row.key * dt,
                                                            final.t_s)
    k = t_s = errors = ol_err = cf = f_est = f_cov = None
    f_final = None
    if fin_row.filter_est is not None and fin_row.filter_cov is not None:
        f_final = filter_summary(fin_row.filter_est[0], fin_row.filter_cov[0], sensor_truth,
                                 core.filter.summary if core.filter is not None else None)
    if keep_rows:
        every = Rows.concatenate(kept)
        err = every.errors
        assert err is not None
        is_out = output_rows(every.key, n, step)
        k, t_s, errors = every.key[is_out], every.t_s[is_out], err.at(is_out)
        if every.filter_est is not None and every.filter_cov is not None:
            f_est, f_cov = every.filter_est[is_out], every.filter_cov[is_out]
        if olp is not None:
            ol = np.concatenate(kept_ol)[is_out]
            ol_err = NavErrors(t_s, ol[:, 0], ol[:, 1], ol[:, 2])
        if case is not None:
            cf = closed_form_errors(case, world, k * dt, t_s)
    timing["total"] = timing.get("total", 0.0) + time.perf_counter() - t_start
    return OfflineResult(
        scenario=sc, scenario_path=scenario_path, overrides=tuple(overrides),
        mode=sc.nav.mode, k=k, t_s=t_s, errors=errors, open_loop=ol_err, closed_form=cf,
        final=final, open_loop_final=ol_final, closed_form_final=cf_final,
        closed_form_cases=active_cases(world) if case is not None else (),
        n_imu=n, n_encoder=core.counters.received["encoder"] if cfg.rins else 0,
        nav_final={"C_nb": fin_row.C_nb[0], "v_n": fin_row.v_n[0],
                   "lat_rad": float(fin_row.lat_rad[0]), "lon_rad": float(fin_row.lon_rad[0]),
                   "h_m": float(fin_row.h_m[0])},
        n_rows=n_rows,
        max_abs={key: [float(x) for x in max_abs[i]] for i, (key, _) in enumerate(_KEYS)},
        timing_s=timing, filter_final=f_final, filter_est=f_est, filter_cov=f_cov,
    )


def run_offline(scenario: Scenario, *, scenario_path: str | None = None,
                overrides: tuple[str, ...] = (), chunk: int = CHUNK,
                progress: ProgressFn | None = None, open_loop: bool = True,
                keep_rows: bool = True, on_rows: Callable[[NavErrors], None] | None = None,
                on_filter: Callable[[Rows], None] | None = None,
                on_open_loop: Callable[[NavErrors], None] | None = None,
                threads: int = 2,
                truth_memo: dict[tuple[int, int], tuple[FloatArray, FloatArray]] | None = None,
                table_memo: TableMemo | None = None) -> OfflineResult:
    """Run a scenario through the core: simulate, navigate, compare (module docstring).

    Parameters
    ----------
    scenario : Scenario
    scenario_path : str, optional
        Recorded in the summary.
    overrides : tuple of str
        Recorded in the summary.
    chunk : int
        IMU samples per chunk (the result does not depend on it).
    progress : callable, optional
        Called as ``progress(done, total)`` as the samples are navigated (a verb passes
        :meth:`rins_nav.verbs.progress.Progress.update`).
    open_loop : bool
        Also compute the paper's open-loop view (see :func:`navigate`).
    keep_rows, on_rows, on_filter, on_open_loop
        See :func:`navigate` (``rins sim`` writes the rows as they come, keeping none).
    threads : int
        2: generate the next chunk of samples while the current one is navigated, and
        evaluate the error-free samples in two halves at once (:class:`Prefetch`,
        :attr:`rins_sim.world.imu_model.SensorTruth.threads`); 1: everything in this thread
        (e.g. a campaign's worker processes). The result does not depend on it.
    truth_memo : dict, optional
        The error-free samples shared by the runs of one truth
        (:class:`rins_sim.world.simulate.ImuStream`; the result does not depend on it).
    table_memo : TableMemo, optional
        The table's part of the increments shared by the runs of one table (see
        :func:`navigate`).

    Returns
    -------
    OfflineResult

    Raises
    ------
    ConfigError
        For a scenario the navigation cannot run (:func:`check_scenario`).
    """
    check_offline(scenario)
    t_start = time.perf_counter()
    sc = scenario
    world = World.from_scenario(sc)
    encoder = SimEncoder(sc, world) if sc.nav.mode == "rins" else None
    dt = 1.0 / sc.imu.rate_hz
    prefetch = threads >= 2
    world.sensor.threads = min(world.sensor.threads, threads)
    if prefetch:  # the truth is then read from two threads: build it up front
        world.body.prepare(sc.n_imu_samples * dt + 1.0)

    def truth_at(k: NDArray[np.int64]) -> tuple[FloatArray, FloatArray, FloatArray,
                                                 FloatArray, FloatArray]:
        tr = world.truth(k * dt)
        return tr.C_nb, tr.v_n, tr.lat_rad, tr.lon_rad, tr.h_m

    return navigate(sc, world, sc.n_imu_samples, ImuStream(sc, world, truth_memo), encoder,
                    truth_at,
                    scenario_path=scenario_path, overrides=overrides, chunk=chunk,
                    progress=progress, timing_s={"generation": time.perf_counter() - t_start},
                    open_loop=open_loop, keep_rows=keep_rows, on_rows=on_rows,
                    on_filter=on_filter, on_open_loop=on_open_loop,
                    sensor_truth=draw_unit(sc.imu),
                    prefetch=prefetch, table_memo=table_memo)
