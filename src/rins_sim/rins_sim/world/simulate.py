"""Scenario -> IMU samples, encoder readings and truth, offline or as streams.

Time base: ``dt_s = 1 / imu.rate_hz``, index ``k``, stamp ``t_k = epoch_s + k * dt_s`` (never
accumulated). ``k = 0`` is the scenario start: the initial truth and the first encoder
reading. IMU samples are ``k = 1 .. n`` with ``n = round(duration_s * rate_hz)``; sample
``k`` of ``"increment"`` output covers ``(t_{k-1}, t_k]``. The physics is evaluated in time
since the start, ``k * dt_s``, so a large epoch costs no precision.

:func:`simulate` and the streams (:class:`ImuStream`, :class:`EncoderStream`) give the same
numbers to the last bit, whatever the chunk sizes.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.world.body_motion import (
    TRAJECTORIES,
    BodyMotion,
    BodyState,
    MarineBody,
    StationaryBody,
    StraightAndTurn,
)
from rins_sim.world.earth import EarthModel
from rins_sim.world.imu_model import (
    ImuErrorModel,
    ImuSamples,
    ImuSimulator,
    NoiseModel,
    SensorTruth,
    run_seed_sequences,
)
from rins_sim.world.scenario import Scenario, WorldConfig
from rins_sim.world.trajectory_file import file_trajectory
from rins_sim.world.turntable import (
    EncoderModel,
    TurntableMotion,
    dcm_from_angles,
    turntable_from_config,
)

FloatArray = NDArray[np.float64]


def body_from_config(cfg: WorldConfig) -> BodyMotion:
    """Build the body trajectory of the shared (world) section of a scenario."""
    em = EarthModel(rotation=cfg.earth_rotation)
    lat, lon = np.deg2rad(cfg.latitude_deg), np.deg2rad(cfg.longitude_deg)
    if cfg.trajectory == "stationary":
        return StationaryBody(float(lat), float(lon), cfg.height_m,
                              float(np.deg2rad(cfg.heading_deg)), em)
    if cfg.trajectory == "straight_and_turn":
        return StraightAndTurn(
            float(lat), float(lon), cfg.height_m, float(np.deg2rad(cfg.heading_deg)),
            cfg.speed_mps, cfg.straight_s, float(np.deg2rad(cfg.turn_rate_dps)),
            float(np.deg2rad(cfg.turn_deg)), em,
        )
    if cfg.trajectory == "marine":
        d = np.deg2rad
        return MarineBody(
            float(lat), float(lon), cfg.height_m, float(d(cfg.heading_deg)), cfg.speed_mps,
            cfg.straight_s, float(d(cfg.turn_rate_dps)), float(d(cfg.turn_deg)), em,
            roll_amp_rad=float(d(cfg.roll_amplitude_deg)), roll_period_s=cfg.roll_period_s,
            pitch_amp_rad=float(d(cfg.pitch_amplitude_deg)),
            pitch_period_s=cfg.pitch_period_s, yaw_amp_rad=float(d(cfg.yaw_amplitude_deg)),
            yaw_period_s=cfg.yaw_period_s, heave_amp_m=cfg.heave_amplitude_m,
            heave_period_s=cfg.heave_period_s,
        )
    if cfg.trajectory == "file":
        return file_trajectory(cfg.trajectory_file, em, cfg.duration_s)
    raise ValueError(f"unknown trajectory {cfg.trajectory!r}; allowed: {', '.join(TRAJECTORIES)}")


@dataclass(frozen=True, eq=False)
class World:
    """The simulated world of a scenario: body, turntable, encoder and IMU models.

    Attributes
    ----------
    scenario : Scenario
    body : BodyMotion
    table : TurntableMotion
    encoder : EncoderModel
    sensor : SensorTruth
    errors : ImuErrorModel
    noise : NoiseModel
    """

    scenario: Scenario
    body: BodyMotion
    table: TurntableMotion
    encoder: EncoderModel
    sensor: SensorTruth
    errors: ImuErrorModel
    noise: NoiseModel

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> World:
        """Build every model of a scenario."""
        body = body_from_config(scenario.world)
        table = turntable_from_config(scenario.turntable)
        tt = scenario.turntable
        enc = EncoderModel(table, float(np.deg2rad(tt.encoder_resolution_deg)),
                           tt.encoder_latency_s)
        return cls(scenario, body, table, enc, SensorTruth(body, table),
                   ImuErrorModel.from_config(scenario.imu), NoiseModel.from_config(scenario.imu))

    @property
    def epoch_s(self) -> float:
        """Stamp of the scenario start [s]."""
        return self.scenario.world.epoch_s

    def truth(self, t_rel_s: ArrayLike) -> Truth:
        """Truth at times since the start ``t_rel_s`` (shape (n,)) [s] (fields lazy)."""
        return Truth(self, t_rel_s)


@dataclass(frozen=True, eq=False)
class EncoderReadings:
    """Encoder readings of every table axis.

    Attributes
    ----------
    t_s : ndarray, shape (m,)
        Stamps [s] (absolute: ``epoch_s + j * dt``).
    angles_rad : ndarray, shape (m, n_axes)
        Axis angles, outer to inner, unwrapped, quantized, delayed by the latency [rad].
    rates_rps : ndarray, shape (m, n_axes)
        Axis rates [rad/s].
    axes : tuple of str
        Axis names (sensor axes ``"x"|"y"|"z"``), outer to inner.
    axis_units : ndarray, shape (n_axes, 3)
        Axis unit vectors (outer in B, inner in the outer gimbal frame).
    resolution_rad : float
        Quantization step [rad], 0 = ideal.

    Notes
    -----
    ``C_bs = R(axes[0], angles[:, 0]) @ R(axes[1], angles[:, 1])``, see
    :func:`rins_sim.world.turntable.dcm_from_angles`.
    """

    t_s: FloatArray
    angles_rad: FloatArray
    rates_rps: FloatArray
    axes: tuple[str, ...]
    axis_units: FloatArray
    resolution_rad: float


class Truth:
    """True state at a set of stamps, computed on first access of each field.

    Parameters
    ----------
    world : World
    t_rel_s : ndarray, shape (m,)
        Times since the scenario start [s].

    Attributes
    ----------
    t_s : ndarray, shape (m,)
        Stamps [s] (absolute: ``epoch_s + t_rel_s``).
    t_rel_s : ndarray, shape (m,)
        Times since the start [s].
    C_nb : ndarray, shape (m, 3, 3)
        Body-to-NED DCM.
    v_n : ndarray, shape (m, 3)
        Velocity, NED [m/s].
    lat_rad, lon_rad, h_m : ndarray, shape (m,)
        Position (WGS-84).
    C_bs : ndarray, shape (m, 3, 3)
        True sensor-to-body DCM (table).
    table_angles_rad : ndarray, shape (m, n_axes)
        True table angles (unquantized, no latency) [rad].
    omega_bs_s : ndarray, shape (m, 3)
        True table rate, S relative to B, in S [rad/s].
    omega_is_s : ndarray, shape (m, 3)
        Instantaneous true gyro input [rad/s].
    f_s : ndarray, shape (m, 3)
        Instantaneous true specific force in S [m/s^2].

    Notes
    -----
    The fields are plain arrays once read; nothing is computed for fields never used, so
    :func:`simulate` stays cheap for long runs.
    """

    def __init__(self, world: World, t_rel_s: ArrayLike) -> None:
        self._world = world
        self.t_rel_s = np.atleast_1d(np.asarray(t_rel_s, dtype=float))
        self.t_s = world.epoch_s + self.t_rel_s

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @cached_property
    def _state(self) -> BodyState:
        return self._world.body.state(self.t_rel_s)

    @cached_property
    def _sensor(self) -> tuple[FloatArray, FloatArray]:
        return self._world.sensor.at(self.t_rel_s)

    @property
    def C_nb(self) -> FloatArray:  # noqa: D102 - documented in the class
        return self._state.C_nb

    @property
    def v_n(self) -> FloatArray:  # noqa: D102
        return self._state.v_n

    @property
    def lat_rad(self) -> FloatArray:  # noqa: D102
        return self._state.lat_rad

    @property
    def lon_rad(self) -> FloatArray:  # noqa: D102
        return self._state.lon_rad

    @property
    def h_m(self) -> FloatArray:  # noqa: D102
        return self._state.h_m

    @cached_property
    def table_angles_rad(self) -> FloatArray:  # noqa: D102
        return self._world.table.angles(self.t_rel_s)

    @cached_property
    def C_bs(self) -> FloatArray:  # noqa: D102
        return dcm_from_angles(self._world.table.axes, self.table_angles_rad)

    @cached_property
    def omega_bs_s(self) -> FloatArray:  # noqa: D102
        return self._world.table.omega_bs_s(self.t_rel_s)

    @property
    def omega_is_s(self) -> FloatArray:  # noqa: D102
        return self._sensor[0]

    @property
    def f_s(self) -> FloatArray:  # noqa: D102
        return self._sensor[1]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Everything :func:`simulate` produces.

    Attributes
    ----------
    scenario : Scenario
    kind : str
        ``"increment"`` (samples are means over ``(t_{k-1}, t_k]``) or ``"rate"``.
    dt_s : float
        IMU sampling interval [s].
    epoch_s : float
        Stamp of the scenario start (``k = 0``) [s].
    k : ndarray of int64, shape (n,)
        IMU sample indices ``1 .. n``.
    t_s : ndarray, shape (n,)
        IMU stamps ``epoch_s + k * dt_s`` [s].
    omega_is_s : ndarray, shape (n, 3)
        Measured gyro output, S relative to inertial, in S [rad/s].
    f_s : ndarray, shape (n, 3)
        Measured specific force, in S [m/s^2].
    omega_true_s, f_true_s : ndarray, shape (n, 3)
        The same without sensor errors (exact means or samples of the truth).
    encoder_imu : EncoderReadings
        Encoder readings at the IMU stamps ``k = 0 .. n`` (n + 1 rows).
    encoder : EncoderReadings
        Encoder readings at ``turntable.encoder_rate_hz`` from the start to the end.
    truth : Truth
        Truth at ``k = 0 .. n`` (n + 1 rows; each field computed on first access).
    """

    scenario: Scenario
    kind: str
    dt_s: float
    epoch_s: float
    k: NDArray[np.int64]
    t_s: FloatArray
    omega_is_s: FloatArray
    f_s: FloatArray
    omega_true_s: FloatArray
    f_true_s: FloatArray
    encoder_imu: EncoderReadings
    encoder: EncoderReadings
    truth: Truth

    @property
    def n(self) -> int:
        """Number of IMU samples."""
        return int(self.t_s.shape[0])


class ImuStream(ImuSimulator):
    """The IMU samples of a scenario, chunk by chunk (:meth:`next`, :meth:`samples_until`).

    Parameters
    ----------
    scenario : Scenario
    world : World, optional
        Reuse already built models.
    truth_memo : dict, optional
        Shared error-free values of scenarios with this one's truth
        (:class:`~rins_sim.world.imu_model.ImuSimulator`; :func:`truth_key` says which).
    """

    def __init__(self, scenario: Scenario, world: World | None = None,
                 truth_memo: dict[tuple[int, int], tuple[FloatArray, FloatArray]] | None = None
                 ) -> None:
        self.world = world if world is not None else World.from_scenario(scenario)
        imu = scenario.imu
        seeds = run_seed_sequences(imu.seed, imu.run)
        super().__init__(self.world.sensor, self.world.errors, self.world.noise,
                         imu.rate_hz, imu.output, seeds["noise"], scenario.world.epoch_s,
                         rrw_seed=seeds["rrw"], truth_memo=truth_memo)
        self.n_total = scenario.n_imu_samples

    @property
    def remaining(self) -> int:
        """Samples left until the end of the scenario's duration."""
        return max(0, self.n_total - self.k)


def truth_key(scenario: Scenario) -> str:
    """What the error-free IMU samples of a scenario depend on, as a text.

    The body (the shared section), the table and the IMU's rate and output kind; not the
    IMU's errors, noise or seeds. Two scenarios with the same key have the same
    ``omega_true_s`` and ``f_true_s`` sample for sample.
    """
    return repr((scenario.values("shared"), scenario.values("turntable"),
                 scenario.imu.rate_hz, scenario.imu.output))


class EncoderStream:
    """Encoder readings of a scenario at a fixed rate, chunk by chunk.

    Reading ``j`` is stamped ``epoch_s + j / rate_hz``, ``j = 0, 1, ...``.

    Parameters
    ----------
    scenario : Scenario
    rate_hz : float, optional
        Reading rate [Hz]; defaults to ``turntable.encoder_rate_hz``. Pass
        ``scenario.imu.rate_hz`` for readings at the IMU stamps.
    world : World, optional
    """

    def __init__(self, scenario: Scenario, rate_hz: float | None = None,
                 world: World | None = None) -> None:
        self.world = world if world is not None else World.from_scenario(scenario)
        self.rate_hz = float(scenario.turntable.encoder_rate_hz if rate_hz is None else rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.epoch_s = scenario.world.epoch_s
        self.j = 0
        self.n_total = int(np.floor(scenario.world.duration_s * self.rate_hz + 1e-9)) + 1

    @property
    def remaining(self) -> int:
        """Readings left until the end of the scenario's duration (start reading included)."""
        return max(0, self.n_total - self.j)

    def next(self, n: int) -> EncoderReadings:
        """The next ``n`` readings."""
        j = np.arange(self.j, self.j + n, dtype=np.int64)
        self.j += n
        t = j * self.dt_s
        ang, rat = self.world.encoder.read(t)
        tab = self.world.table
        return EncoderReadings(t_s=self.epoch_s + t, angles_rad=ang, rates_rps=rat,
                               axes=tab.axes, axis_units=tab.axis_units,
                               resolution_rad=self.world.encoder.resolution_rad)


def simulate(scenario: Scenario) -> SimulationResult:
    """Run a scenario offline.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    SimulationResult
        IMU samples ``k = 1 .. n``, encoder readings and truth; identical to what
        :class:`ImuStream` and :class:`EncoderStream` give.
    """
    world = World.from_scenario(scenario)
    imu = ImuStream(scenario, world)
    n = imu.n_total
    samples: ImuSamples = imu.next(n)
    enc_imu = EncoderStream(scenario, scenario.imu.rate_hz, world).next(n + 1)
    enc = EncoderStream(scenario, None, world)
    encoder = enc.next(enc.n_total)
    t_rel = np.arange(n + 1, dtype=np.int64) * imu.dt_s
    truth = world.truth(t_rel)
    return SimulationResult(
        scenario=scenario, kind=scenario.imu.output, dt_s=imu.dt_s,
        epoch_s=scenario.world.epoch_s, k=samples.k, t_s=samples.t_s,
        omega_is_s=samples.omega_is_s, f_s=samples.f_s, omega_true_s=samples.omega_true_s,
        f_true_s=samples.f_true_s, encoder_imu=enc_imu, encoder=encoder, truth=truth,
    )
