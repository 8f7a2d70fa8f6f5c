"""The streaming navigator: everything between "a message arrived" and "a row is due".

Every navigation in rins goes through :class:`StreamNavigator`: ``rins sim`` and the report
(:func:`rins_nav.core.offline.run_offline`), offline bag replay
(:mod:`rins_nav.bag.renav`), campaigns and the navigation node
(:mod:`rins_nav.nodes.nav_node`). The node only subscribes, decodes, pushes and publishes;
the offline paths push whole blocks of samples in order. Both reach the same code below, so
a live run and an offline run of one scenario cannot drift apart: they build the navigator
with one factory (:meth:`StreamConfig.from_scenario`), unwrap and interpolate the encoder
the same way, use the same time base and pick the same output rows.

What it owns
------------
* **Stamps to samples.** With ``nav.time_base: grid`` (simulation, bags of rins runs) an IMU
  stamp must be on the grid ``epoch + k / imu_rate`` (:class:`rins_sim.world.grid.SampleGrid`,
  integer nanoseconds) and the time given to the mechanization is rebuilt as ``k * dt``, the
  world's own floats; an encoder stamp is on ``epoch + j / encoder_rate`` and its time is
  ``j * dt_enc``. With ``stamps`` (hardware) the stamps are taken as measured: times are
  ``(stamp - t0) * 1e-9`` from the first IMU stamp ``t0`` (the initial state), so jitter, a
  drifting rate and dropped samples are integrated over the real intervals.
* **Order, duplicates, holes.** Samples are integrated in stamp order whatever the arrival
  order. Rejected (counted by kind, never integrated): non-finite values, a wrong
  ``frame_id`` or table axes, a stamp off the grid or outside the run (grid), a duplicate, a
  stamp older than the last one integrated, an encoder reading more than
  ``nav.max_encoder_gap_s`` after the last accepted one. On the grid a *hole* (a missing
  sample while later ones have arrived) is waited for ``nav.max_wait_s`` of the caller's
  clock (:meth:`StreamNavigator.poll`); then the next sample covers the longer interval
  (IMU) or the interpolation spans the hole (encoder, within the gap limit).
* **The encoder.** Angles are unwrapped causally (each step takes the ``2 pi`` branch closest
  to the rate-predicted step, the count of whole turns is added to the raw angle, so angles
  that never wrap pass unchanged) and interpolated linearly to each IMU stamp from the two
  readings around it (:func:`rins_nav.core.mechanization.interpolate_encoder`). A sample is
  integrated once a reading *after* its stamp has arrived (or the grid's last reading has).
* **The navigator**: :class:`rins_nav.core.mechanization.Navigator` built from the config
  (mode, sample kind of ``imu.output``, table axes, Earth model, corrections, initial state).
* **The filter** (``nav.filter: ekf``): :class:`rins_nav.core.kalman.ErrorStateFilter`
  around the navigator: alignment, updates at its epochs, feedback; its estimates and
  covariance ride on the rows. Fixes from a topic come by :meth:`StreamNavigator.push_fix`.
* **Rows.** States at the output rows (grid: ``k = round(j imu_rate / output_rate)`` and the
  last sample; stamps: the first sample at or after each ``t0 + j / output_rate``) and, where
  a truth is known for the row (pushed as messages or as arrays), the errors
  (:func:`rins_nav.core.nav_errors.nav_errors`).

Everything is pure numpy (no rclpy); the clock for the waiting policy is the caller's.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_nav.core.inputs import ImuFrame, JointMap, StartCheck
from rins_nav.core.kalman import Aiding, ErrorStateFilter, FilterConfig
from rins_nav.core.mechanization import Navigator, TableMemo, interpolate_encoder, table_axes
from rins_nav.core.nav_errors import NavErrors, nav_errors
from rins_sim.errors import ConfigError
from rins_sim.world import frames
from rins_sim.world.earth import EarthModel
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import Scenario, table_joint_names

FloatArray = NDArray[np.float64]
Int64Array = NDArray[np.int64]

TWO_PI = 2.0 * math.pi

REJECT_KINDS: tuple[str, ...] = (
    "non_finite", "wrong_frame_id", "off_grid", "out_of_range", "duplicate_stamp",
    "time_backwards", "wrong_axes", "encoder_gap",
)
"""Kinds of rejected messages (the node's diagnostics keys ``rejected_<kind>``)."""
GAVE_UP_KINDS: tuple[str, ...] = ("imu_missing", "encoder_missing")
"""Kinds of messages given up after ``max_wait_s`` (diagnostics keys ``gave_up_<kind>``)."""

PENDING_ROWS_MAX = 100_000
"""Rows kept waiting for their truth; older ones are published without errors."""
TRUTH_BUFFER_MAX = 200_000
"""Truth values kept for rows not yet integrated (stamps time base)."""
TRUTH_SEEN_WINDOW = 100_000
"""Truth samples remembered for duplicate detection (grid); older ones are refused."""
LATENCY_KEEP = 100_000
"""Most recent per-sample latencies kept for the percentiles."""
FIXES_KEEP = 1_000
"""Position fixes (topic) kept until their epoch."""


# ---------------------------------------------------------------------------------------------
# configuration


@dataclass(frozen=True)
class InitialState:
    """The state the navigation starts from (perfect alignment: the true initial state).

    Attributes
    ----------
    C_nb : ndarray, shape (3, 3)
        Body-to-NED DCM.
    v_n : ndarray, shape (3,)
        Velocity, NED [m/s].
    lat_rad, lon_rad, h_m : float
        WGS-84 position.
    """

    C_nb: FloatArray
    v_n: FloatArray
    lat_rad: float
    lon_rad: float
    h_m: float


@dataclass(frozen=True)
class StreamConfig:
    """Everything the streaming navigator needs, frozen.

    Built by :meth:`from_scenario` from a scenario (a file, the node's parameters and its
    peers, or a bag's stored scenario); see the module docstring for the time bases.

    Attributes
    ----------
    mode : {"cins", "rins"}
    time_base : {"grid", "stamps"}
    epoch_s : float
        Stamp of the initial state on the grid [s] (``grid`` only).
    imu_rate_hz : float
        IMU sample rate (the grid's; nominal for ``stamps``) [Hz].
    samples : {"mean", "instantaneous"}
        What a rate sample is (``imu.output`` increment / rate).
    n_imu : int or None
        Samples of the run (``grid``: ``k = 1 .. n_imu``); None runs until stopped.
    encoder_rate_hz : float
        Encoder reading rate (the grid's; nominal for ``stamps``) [Hz].
    n_encoder : int or None
        Readings of the run (``grid``: ``j = 0 .. n_encoder - 1``); None: unbounded.
    axis_units : ndarray, shape (n_axes, 3)
        Table axes, outer to inner (empty for a CINS).
    initial : InitialState
    earth_model : EarthModel
    coning_correction, sculling_correction : bool
    output_rate_hz : float
    max_wait_s : float
        Wall-clock wait for a hole in a grid stream [s].
    max_encoder_gap_s : float
        Largest step between accepted encoder readings [s].
    sensor_frame_id, body_frame_id : str
        Expected frames of the IMU messages and of the encoder (``body -> sensor``).
    vertical : dict
        The navigator's vertical-channel arguments (``nav.vertical_channel``,
        :func:`rins_nav.core.vertical.navigator_kwargs`); empty for ``free``.
    filter : FilterConfig or None
        The error-state Kalman filter (``nav.filter: ekf``, :mod:`rins_nav.core.kalman`).
    aiding : Aiding or None
        The filter's simulated measurement sources (fixes from a topic are pushed with
        :meth:`StreamNavigator.push_fix`).
    imu_axes : str
        ``nav.imu_axes``: how the messages' axes map onto S (:mod:`rins_nav.core.inputs`).
    imu_mounting_rpy_deg : tuple of float
        ``nav.imu_mounting_rpy_deg``: the IMU's mounting rotation in B [deg].
    encoder_source : {"reading", "joint_states"}
        ``nav.encoder_source``: where a RINS takes the table angles.
    table_joint_names : tuple of str
        The table's joints in ``sensor_msgs/JointState``, outer to inner.
    """

    mode: str
    time_base: str
    epoch_s: float
    imu_rate_hz: float
    samples: str
    n_imu: int | None
    encoder_rate_hz: float
    n_encoder: int | None
    axis_units: FloatArray
    initial: InitialState
    earth_model: EarthModel
    coning_correction: bool
    sculling_correction: bool
    output_rate_hz: float
    max_wait_s: float
    max_encoder_gap_s: float
    sensor_frame_id: str = "imu_link"
    body_frame_id: str = "base_link"
    vertical: dict[str, Any] = field(default_factory=dict)
    filter: FilterConfig | None = None
    aiding: Aiding | None = None
    imu_axes: str = "frd"
    imu_mounting_rpy_deg: tuple[float, ...] = (0.0, 0.0, 0.0)
    encoder_source: str = "reading"
    table_joint_names: tuple[str, ...] = ()

    @property
    def rins(self) -> bool:
        """The IMU turns on a table (the encoder is needed)."""
        return self.mode == "rins"

    @property
    def n_axes(self) -> int:
        """Table axes navigated (0 for a CINS)."""
        return int(self.axis_units.shape[0]) if self.rins else 0

    @classmethod
    def from_scenario(cls, scenario: Scenario, world: Any = None) -> StreamConfig:
        """The configuration of a scenario's navigation.

        ``nav.config_source: peers`` takes the IMU rate and output kind from the ``imu``
        section and the table axes and encoder rate from the ``turntable`` section (a
        simulation, or a node that asked its peers); ``parameters`` takes them from
        ``nav.imu_rate_hz``, ``nav.imu_output``, ``nav.table_axes`` and
        ``nav.encoder_rate_hz`` (a node on hardware topics). ``nav.initial_state: world``
        starts from the scenario's true state at the start (of ``world``, the scenario's
        :class:`rins_sim.world.simulate.World` when the caller has built it already);
        ``parameters`` from ``nav.initial_*``.

        Raises
        ------
        ConfigError
            For ``nav.mode: cins`` with a turning IMU, or a RINS without table axes.
        """
        from rins_nav.core import vertical
        from rins_sim.world.simulate import World
        from rins_sim.world.turntable import turntable_from_config

        sc = scenario
        nv = sc.nav
        check_scenario(sc)
        if nv.config_source == "peers":
            rate, output = sc.imu.rate_hz, sc.imu.output
            table = turntable_from_config(sc.turntable)
            units = np.asarray(table.axis_units, dtype=float).reshape(-1, 3)
            enc_rate = sc.turntable.encoder_rate_hz
        else:
            rate, output = nv.imu_rate_hz, nv.imu_output
            names = () if nv.table_axes == "none" else tuple(nv.table_axes.split(","))
            units = table_axes(names).reshape(-1, 3)
            enc_rate = nv.encoder_rate_hz
        if nv.mode == "rins" and units.shape[0] == 0:
            raise ConfigError("nav.table_axes: 'none' leaves a RINS without table axes; name "
                              "the axes (e.g. 'x' or 'x,z') or use nav.mode 'cins'")
        if nv.vertical_channel == "aided" and nv.time_base != "grid":
            raise ConfigError("nav.vertical_channel: 'aided' takes its height source from the "
                              "simulated world, so it needs nav.time_base 'grid'; on hardware "
                              "topics use 'fixed' or 'free'")
        filt = aiding = None
        if nv.filter == "ekf":
            filt = FilterConfig.from_scenario(sc, nav_earth_model(sc).omega_ie_rps)
            if (filt.fix_every and filt.fix_source == "sim") or filt.velocity_every:
                world = world or World.from_scenario(sc)
            aiding = Aiding.simulated(filt, world, sc.imu.seed, sc.imu.run)
        if nv.initial_state == "world" or nv.vertical_channel == "aided":
            world = world or World.from_scenario(sc)
        vert: dict[str, Any] = {}
        if nv.vertical_channel != "free":
            vert = vertical.navigator_kwargs(sc, world)
            if nv.initial_state == "parameters" and nv.vertical_channel == "fixed":
                vert["fixed_height_m"] = float(nv.initial_height_m)
        if nv.initial_state == "world":
            truth0 = world.truth(np.zeros(1))
            initial = InitialState(np.array(truth0.C_nb[0]), np.array(truth0.v_n[0]),
                                   float(truth0.lat_rad[0]), float(truth0.lon_rad[0]),
                                   float(truth0.h_m[0]))
        else:
            r, p, y = (math.radians(a) for a in nv.initial_rpy_deg)
            initial = InitialState(frames.euler_to_dcm(r, p, y),
                                   np.array(nv.initial_velocity_ned_mps, dtype=float),
                                   math.radians(nv.initial_latitude_deg),
                                   math.radians(nv.initial_longitude_deg),
                                   float(nv.initial_height_m))
        grid = nv.time_base == "grid"
        duration = sc.world.duration_s
        return cls(
            mode=nv.mode, time_base=nv.time_base, epoch_s=sc.world.epoch_s,
            imu_rate_hz=float(rate), samples="mean" if output == "increment" else "instantaneous",
            n_imu=int(round(duration * rate)) if grid else None,
            encoder_rate_hz=float(enc_rate),
            n_encoder=int(math.floor(duration * enc_rate + 1e-9)) + 1 if grid else None,
            axis_units=units, initial=initial, earth_model=nav_earth_model(sc),
            coning_correction=nv.coning_correction,
            sculling_correction=nv.sculling_correction, output_rate_hz=nv.output_rate_hz,
            max_wait_s=nv.max_wait_s, max_encoder_gap_s=nv.max_encoder_gap_s,
            sensor_frame_id=sc.world.sensor_frame_id, body_frame_id=sc.world.body_frame_id,
            vertical=vert, filter=filt, aiding=aiding, imu_axes=nv.imu_axes,
            imu_mounting_rpy_deg=tuple(nv.imu_mounting_rpy_deg),
            encoder_source=nv.encoder_source,
            table_joint_names=_joint_names(sc, int(units.shape[0])))

    def output_indices(self) -> Int64Array:
        """Grid indices of the output rows: ``round(j imu_rate / output_rate)``, j >= 0."""
        if self.n_imu is None:
            raise ValueError("output indices need a grid with a known number of samples")
        return output_indices(self.n_imu, self.imu_rate_hz, self.output_rate_hz)

    def make_navigator(self, angles0_rad: ArrayLike = (),
                       rates0_rps: ArrayLike | None = None,
                       table_memo: TableMemo | None = None) -> Navigator:
        """The navigator on the initial state (encoder angles and rates at the start: RINS).

        ``table_memo``: see :class:`rins_nav.core.mechanization.TableMemo` (RINS only).
        """
        ini = self.initial
        table: dict[str, Any] = {}
        if self.rins:
            table = {"axes": self.axis_units, "angles0_rad": angles0_rad,
                     "rates0_rps": rates0_rps, "table_memo": table_memo}
        return Navigator(0.0, ini.C_nb, ini.v_n, ini.lat_rad, ini.lon_rad, ini.h_m,
                         earth_model=self.earth_model, coning_correction=self.coning_correction,
                         sculling_correction=self.sculling_correction, samples=self.samples,
                         **table, **self.vertical)


def _joint_names(scenario: Scenario, n_axes: int) -> tuple[str, ...]:
    """The table's joints in ``sensor_msgs/JointState``, outer to inner.

    ``nav.table_joint_names``, else the rins turntable's for its number of axes.

    Raises
    ------
    ConfigError
        When the names given do not name each axis once.
    """
    from rins_sim.world.urdf import joint_names

    if scenario.nav.mode != "rins" or n_axes == 0:
        return ()
    names = table_joint_names(scenario)
    if not names:
        return joint_names(n_axes) if n_axes in (1, 2) else ()
    if len(names) != n_axes and scenario.nav.encoder_source == "joint_states":
        raise ConfigError(f"nav.table_joint_names: {','.join(names)!r} names {len(names)} "
                          f"joint(s), but the table has {n_axes} axis(es); rule: one joint per "
                          "table axis, outer to inner")
    return names


def nav_earth_model(scenario: Scenario) -> EarthModel:
    """The navigation's Earth model from ``nav.earth_model`` (``world`` follows the world)."""
    em = scenario.nav.earth_model
    if em == "wgs84":
        return EarthModel(rotation=True)
    if em == "wgs84_no_rotation":
        return EarthModel(rotation=False)
    return EarthModel(rotation=scenario.world.earth_rotation)


def output_indices(n: int, rate_hz: float, output_rate_hz: float) -> Int64Array:
    """Sample indices of the output rows of ``n`` samples: ``round(j rate / output_rate)``.

    An array of the whole run; a navigation tests its blocks with :func:`output_rows`.
    """
    step = rate_hz / output_rate_hz
    j = np.arange(int(math.floor(n / step + 1e-9)) + 1)
    return np.unique(np.rint(j * step).astype(np.int64).clip(0, n))


def output_rows(k: Int64Array, n: int, step: float, last: bool = False) -> NDArray[np.bool_]:
    """Which of the sample indices ``k`` (shape (m,), ascending) are output rows.

    The rows of :func:`output_indices` (``step = rate_hz / output_rate_hz``), with the last
    sample ``n`` too when ``last``. Computed from the indices of the block alone, so the row
    list of a run of any length is never held (issue 25: a 1e7 s run built gigabytes of
    indices before its first row).
    """
    k = np.asarray(k, dtype=np.int64)
    if k.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    j_max = int(math.floor(n / step + 1e-9))
    j = np.arange(max(math.floor(k[0] / step) - 1, 0),
                  min(math.ceil(k[-1] / step) + 1, j_max) + 1)
    rows = np.minimum(np.rint(j * step), n).astype(np.int64)
    if last and n >= k[0]:
        rows = np.append(rows, n)
    if rows.shape[0] == 0:
        return np.zeros(k.shape[0], dtype=bool)
    at = np.minimum(np.searchsorted(rows, k), rows.shape[0] - 1)
    return rows[at] == k


def check_scenario(scenario: Scenario) -> None:
    """Refuse scenarios the navigation cannot run.

    Raises
    ------
    ConfigError
        For ``nav.mode: cins`` with an IMU that is not fixed to the body at ``C_bs = I``.
    """
    tt = scenario.turntable
    if scenario.nav.mode == "cins" and scenario.nav.config_source == "peers" and (
        tt.scheme != "none" or tt.start_angle_deg % 360.0 != 0.0
    ):
        raise ConfigError(
            "nav.mode: 'cins' navigates with C_bs = I, so it needs turntable.scheme 'none' "
            f"with turntable.start_angle_deg 0.0 (got scheme {tt.scheme!r}, start "
            f"{tt.start_angle_deg!r} deg); use nav.mode 'rins' for a turning IMU")


# ---------------------------------------------------------------------------------------------
# output


@dataclass(frozen=True, eq=False)
class Rows:
    """Navigation states at some output rows, in order.

    Attributes
    ----------
    key : ndarray of int64, shape (m,)
        Sample index (grid) or stamp [ns] (stamps) of each row.
    stamp_ns : ndarray of int64, shape (m,)
        Header stamp of each row [ns].
    t_s : ndarray, shape (m,)
        Stamp as a float [s]: ``epoch_s + k dt`` (grid), ``stamp * 1e-9`` (stamps).
    samples : ndarray of int64, shape (m,)
        IMU samples integrated up to the row.
    C_nb : ndarray, shape (m, 3, 3)
    v_n : ndarray, shape (m, 3)
    lat_rad, lon_rad, h_m : ndarray, shape (m,)
    errors : NavErrors or None
        Errors against the truth at these rows (all rows have it, or the block is None).
    filter_est : ndarray, shape (m, n_states - 9), or None
        The filter's sensor-error estimates at the rows (SI; ``nav.filter: ekf``).
    filter_cov : ndarray, shape (m, n_states, n_states), or None
        The filter's error-state covariance at the rows (SI).
    """

    key: Int64Array
    stamp_ns: Int64Array
    t_s: FloatArray
    samples: Int64Array
    C_nb: FloatArray
    v_n: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    errors: NavErrors | None = None
    filter_est: FloatArray | None = None
    filter_cov: FloatArray | None = None

    def __len__(self) -> int:
        return int(self.key.shape[0])

    def at(self, index: Any) -> Rows:
        """Some of the rows."""
        return Rows(self.key[index], self.stamp_ns[index], self.t_s[index],
                    self.samples[index], self.C_nb[index], self.v_n[index],
                    self.lat_rad[index], self.lon_rad[index], self.h_m[index],
                    None if self.errors is None else self.errors.at(index),
                    None if self.filter_est is None else self.filter_est[index],
                    None if self.filter_cov is None else self.filter_cov[index])

    def with_errors(self, errors: NavErrors | None) -> Rows:
        """The same rows with their errors."""
        return Rows(self.key, self.stamp_ns, self.t_s, self.samples, self.C_nb, self.v_n,
                    self.lat_rad, self.lon_rad, self.h_m, errors, self.filter_est,
                    self.filter_cov)

    @staticmethod
    def concatenate(parts: Sequence[Rows]) -> Rows:
        """Join consecutive blocks (all with errors, or the result has none)."""
        if not parts:
            return Rows(*(np.zeros((0,) + s) for s in ((), (), (), (), (3, 3), (3,), (), (),
                                                          ())))
        cat = [np.concatenate([getattr(p, f) for p in parts]) for f in _ROW_FIELDS]
        errs = None
        if all(p.errors is not None for p in parts):
            errs = NavErrors(*(np.concatenate([getattr(p.errors, f) for p in parts])
                               for f in ("t_s", "attitude_rad", "velocity_mps", "position_m")))
        extra = [np.concatenate([getattr(p, f) for p in parts])
                 if all(getattr(p, f) is not None for p in parts) else None
                 for f in ("filter_est", "filter_cov")]
        return Rows(*cat, errs, *extra)


_ROW_FIELDS = ("key", "stamp_ns", "t_s", "samples", "C_nb", "v_n", "lat_rad", "lon_rad", "h_m")


@dataclass
class Counters:
    """What the navigator did with its input (the node publishes them as diagnostics)."""

    received: dict[str, int] = field(default_factory=lambda: {"imu": 0, "encoder": 0,
                                                             "truth": 0})
    rejected: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REJECT_KINDS, 0))
    gave_up: dict[str, int] = field(default_factory=lambda: dict.fromkeys(GAVE_UP_KINDS, 0))
    integrated: int = 0
    gaps: dict[str, int] = field(default_factory=lambda: {"imu": 0, "encoder": 0})
    """Samples missing by the nominal rate between accepted ones (``stamps`` time base)."""
    rows: int = 0
    error_rows: int = 0
    rows_without_truth: int = 0


class _Ring:
    """The last ``capacity`` int64 values, in a buffer allocated once (constant memory)."""

    def __init__(self, capacity: int) -> None:
        self._a = np.zeros(capacity, dtype=np.int64)
        self._n = 0  # values ever added

    def __len__(self) -> int:
        return min(self._n, self._a.shape[0])

    def extend(self, values: Int64Array) -> None:
        """Add values (the oldest are overwritten once full)."""
        cap = self._a.shape[0]
        every = np.asarray(values, dtype=np.int64)
        v = every[-cap:]
        self._a[(self._n + every.shape[0] - v.shape[0] + np.arange(v.shape[0])) % cap] = v
        self._n += int(every.shape[0])

    def values(self) -> Int64Array:
        """The values kept (in no particular order)."""
        return self._a[:len(self)].copy()


class _Track:
    """Encoder readings accepted so far (times, unwrapped angles, rates), appended in place.

    Preallocated and compacted when full, so appending one reading and dropping old ones
    cost O(1) on average instead of copying the whole track.
    """

    def __init__(self, n_axes: int, capacity: int = 4096) -> None:
        self._t = np.empty(capacity)
        self._a = np.empty((capacity, n_axes))
        self._r = np.empty((capacity, n_axes))
        self._lo = 0
        self._hi = 0

    def __len__(self) -> int:
        return self._hi - self._lo

    @property
    def t(self) -> FloatArray:
        return self._t[self._lo:self._hi]

    @property
    def a(self) -> FloatArray:
        return self._a[self._lo:self._hi]

    @property
    def r(self) -> FloatArray:
        return self._r[self._lo:self._hi]

    def append(self, t: FloatArray, a: FloatArray, r: FloatArray) -> None:
        m = t.shape[0]
        if self._hi + m > self._t.shape[0]:
            n = self._hi - self._lo
            cap = max(self._t.shape[0], 2 * (n + m))
            for name in ("_t", "_a", "_r"):
                old = getattr(self, name)
                new = np.empty((cap, *old.shape[1:]))
                new[:n] = old[self._lo:self._hi]
                setattr(self, name, new)
            self._lo, self._hi = 0, n
        self._t[self._hi:self._hi + m] = t
        self._a[self._hi:self._hi + m] = a
        self._r[self._hi:self._hi + m] = r
        self._hi += m

    def drop_before(self, i: int) -> None:
        """Forget the first ``i`` readings."""
        self._lo = min(self._hi, self._lo + max(0, i))


Reject = tuple[str, str]
"""A refusal: ``(kind, detail)``, kind one of :data:`REJECT_KINDS`."""


# ---------------------------------------------------------------------------------------------
# the navigator


class StreamNavigator:
    """Buffers, orders and integrates IMU samples and encoder readings; emits rows.

    Parameters
    ----------
    config : StreamConfig
    truth_at : callable, optional
        ``truth_at(keys) -> (C_nb, v_n, lat_rad, lon_rad, h_m)`` for the row keys (arrays);
        the errors of every row are then computed as it is emitted (an offline run that
        knows its truth). Without it the truth comes by :meth:`push_truth`.
    table_memo : TableMemo, optional
        Given to the navigator, and used for the encoder interpolation to the IMU stamps
        (:class:`rins_nav.core.mechanization.TableMemo`: the runs of a campaign cell share
        the table's part of the increments; the rows do not depend on it).

    Notes
    -----
    Push messages one at a time (:meth:`push_imu`, :meth:`push_encoder`, :meth:`push_truth`:
    any order, any rate) or in blocks in order (:meth:`push_imu_block`,
    :meth:`push_encoder_block`); integrate with :meth:`poll` (with the caller's clock for
    the waiting policy) and collect the rows with :meth:`take`. Feeding the same data one
    message at a time, shuffled within the wait window, or in blocks gives bit-identical
    rows.
    """

    def __init__(self, config: StreamConfig, truth_at: Any = None,
                 table_memo: TableMemo | None = None) -> None:
        self.cfg = cfg = config
        self._table_memo = table_memo
        self._truth_at = truth_at
        self.grid = cfg.time_base == "grid"
        self.imu_grid = SampleGrid(cfg.epoch_s, cfg.imu_rate_hz)
        self.enc_grid = SampleGrid(cfg.epoch_s, cfg.encoder_rate_hz)
        self.dt = 1.0 / cfg.imu_rate_hz  # rebuilt times k * dt, as the world computes them
        self.dt_enc = 1.0 / cfg.encoder_rate_hz
        self.counters = Counters()
        self.navigator: Navigator | None = None
        self.status = "waiting for data"
        # IMU: samples ready in key order (key = k on the grid, stamp ns otherwise) ...
        self._ready_key: list[Int64Array] = []
        self._ready_t: list[FloatArray] = []
        self._ready_w: list[FloatArray] = []
        self._ready_f: list[FloatArray] = []
        self._ready_recv: list[Int64Array] = []
        self._one: list[tuple[int, float, Sequence[float], Sequence[float], int]] = []
        # ... and samples held back (out of order on the grid; any on stamps)
        self._held: dict[int, tuple[float, Sequence[float], Sequence[float], int]] = {}
        self._next_key = 1  # grid: the next sample index expected in order
        self._last_key = 0 if self.grid else -1  # key of the last sample integrated
        self._t0_ns: int | None = None  # stamps: the first IMU stamp (the initial state)
        # encoder: accepted readings, unwrapped, in order
        na = max(cfg.n_axes, 1)
        self._track = _Track(na)
        self._dirty = True  # something arrived since the last integration attempt
        self._e_new: list[tuple[float, Sequence[float], Sequence[float]]] = []
        self._e_held: dict[int, tuple[Sequence[float], Sequence[float]]] = {}
        self._e_front = -1  # grid: index of the last accepted reading
        self._e_front_t = -math.inf  # time of the last accepted reading
        self._e_front_ns: int | None = None  # stamps: stamp of the last accepted reading
        self._e_raw_last: FloatArray | None = None
        self._e_turns = np.zeros(na)
        # rows
        if self.grid:
            self._step = cfg.imu_rate_hz / cfg.output_rate_hz
            self._j_max = int(math.floor(int(cfg.n_imu or 0) / self._step + 1e-9))
        else:
            self._next_out_t = 0.0
            self._out_period = 1.0 / cfg.output_rate_hz
        self._out: list[Rows] = []  # states, as integrated
        self._out_err: list[Rows] = []  # states with their errors, as the truth is known
        self._pending: dict[int, Rows] = {}  # single rows waiting for their truth, in order
        self._truth: dict[int, tuple[Any, ...]] = {}
        # grid truth samples seen, by k mod the window (fixed memory, however long the run)
        self._truth_seen = np.full(TRUTH_SEEN_WINDOW, -1, dtype=np.int64)
        self._truth_max = -1
        # waiting policy
        self._blocked_since: int | None = None
        self._blocked_on = ""
        self.latencies_ns = _Ring(LATENCY_KEEP)
        self.filter: ErrorStateFilter | None = None
        self._fixes: list[tuple[int, float, float, float]] = []  # stamp [ns] order
        # real devices (rins_nav.core.inputs): axes and mounting, joint states, start check
        self.imu_frame = ImuFrame(cfg.imu_axes, cfg.imu_mounting_rpy_deg)
        self._joints = JointMap(cfg.table_joint_names)
        self.start_check = StartCheck(cfg.imu_axes, cfg.axis_units if cfg.rins
                                      else np.zeros((0, 3)))
        if not cfg.rins and self.grid:
            self._start(np.zeros(0), None)

    # -- state -----------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        """The run's last sample has been integrated (grid)."""
        return self.grid and self._last_key >= int(self.cfg.n_imu or 0)

    @property
    def last_key(self) -> int:
        """Key of the last integrated sample (grid index, or stamp [ns])."""
        return self._last_key

    @property
    def buffered(self) -> int:
        """IMU samples received and not integrated yet."""
        return len(self._held) + len(self._one) + sum(a.shape[0] for a in self._ready_key)

    # -- input: IMU ------------------------------------------------------------------------
    def push_imu(self, stamp_ns: int, omega_is_s: Sequence[float], f_s: Sequence[float],
                 recv_ns: int = 0, frame_id: str | None = None) -> Reject | None:
        """Take one IMU sample (rate [rad/s] and specific force [m/s^2], sensor frame).

        Returns
        -------
        tuple of (str, str) or None
            ``(kind, detail)`` when the sample is rejected (counted), else None.
        """
        c = self.counters
        c.received["imu"] += 1
        if frame_id is not None and frame_id != self.cfg.sensor_frame_id:
            return self._reject("wrong_frame_id", f"IMU frame_id {frame_id!r}, expected "
                                f"{self.cfg.sensor_frame_id!r}")
        if not _finite(omega_is_s, f_s):
            return self._reject("non_finite", f"IMU sample stamped {stamp_ns} ns")
        omega_is_s, f_s = self.imu_frame.sample(omega_is_s, f_s)
        if self.grid:
            k = self.imu_grid.index(stamp_ns)
            if k is None:
                return self._reject("off_grid", f"IMU stamp {stamp_ns} ns is not on the grid "
                                    f"epoch + k / {self.cfg.imu_rate_hz:g} Hz")
            if not 1 <= k <= int(self.cfg.n_imu or 0):
                return self._reject("out_of_range", f"IMU sample {k} is outside "
                                    f"1..{self.cfg.n_imu}")
            if k in self._held or self._next_key > k > self._last_key:
                return self._reject("duplicate_stamp", f"IMU sample {k} received twice")
            if k <= self._last_key:
                what = "duplicate_stamp" if k == self._last_key else "time_backwards"
                return self._reject(what, f"IMU sample {k} after sample {self._last_key} "
                                    "was integrated")
            t = k * self.dt
            self._dirty = True
            if k == self._next_key:
                self._one.append((k, t, omega_is_s, f_s, recv_ns))
                self._next_key = k + 1
                while self._next_key in self._held:
                    kk = self._next_key
                    self._one.append((kk, *self._held.pop(kk)))
                    self._next_key = kk + 1
            else:
                self._held[k] = (t, omega_is_s, f_s, recv_ns)
            return None
        # stamps: the first sample fixes t0 (the initial state); later ones in stamp order
        if self._t0_ns is None:
            self._t0_ns = int(stamp_ns)
            self._last_key = int(stamp_ns)
            if self.cfg.rins:
                self._maybe_start()
            else:
                self._start(np.zeros(0), None)
            return None
        if stamp_ns in self._held or stamp_ns == self._last_key:
            return self._reject("duplicate_stamp", f"IMU sample stamped {stamp_ns} ns "
                                "received twice")
        if stamp_ns < self._last_key:
            return self._reject("time_backwards", f"IMU stamp {stamp_ns} ns is older than "
                                f"the last one integrated ({self._last_key} ns)")
        self._held[int(stamp_ns)] = ((stamp_ns - self._t0_ns) * 1e-9, omega_is_s, f_s,
                                     recv_ns)
        self._dirty = True
        return None

    def push_imu_block(self, k: Int64Array, omega_is_s: FloatArray, f_s: FloatArray) -> None:
        """Take consecutive grid samples ``k`` (in order, following the last one pushed).

        Raises
        ------
        ValueError
            For indices that do not continue the stream, or non-finite values (a block comes
            from the simulation or a checked bag: a bad one is a programming error).
        """
        if not self.grid:
            raise ValueError("blocks are for the grid time base")
        k = np.asarray(k, dtype=np.int64)
        if k.shape[0] == 0:
            return
        if self._one or self._held or k[0] != self._next_key or np.any(np.diff(k) != 1):
            raise ValueError(f"IMU block {int(k[0])}.. does not continue the stream at "
                             f"{self._next_key}")
        w = np.ascontiguousarray(omega_is_s, dtype=float).reshape(-1, 3)
        f = np.ascontiguousarray(f_s, dtype=float).reshape(-1, 3)
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(f))):
            raise ValueError("IMU block with non-finite values")
        w, f = self.imu_frame.block(w, f)
        self.counters.received["imu"] += int(k.shape[0])
        self._ready_key.append(k)
        self._ready_t.append(k * self.dt)
        self._ready_w.append(w)
        self._ready_f.append(f)
        self._ready_recv.append(np.zeros(k.shape[0], dtype=np.int64))
        self._next_key = int(k[-1]) + 1
        self._dirty = True

    # -- input: position fixes (nav.fix_source topic) ---------------------------------------
    def push_fix(self, stamp_ns: int, lat_rad: float, lon_rad: float, h_m: float
                 ) -> Reject | None:
        """Take one position fix (``sensor_msgs/NavSatFix``) for the filter.

        Every fix is used once, at the first epoch whose fixes are due (every
        ``1 / fix_rate_hz``) at or after both its stamp and its arrival, against the
        solution at its own stamp (a receiver's latency, or delivery out of order with the
        IMU). A fix older than the solution the filter remembers (``TRACK_KEEP`` steps) is
        dropped and counted (``FilterSummary.fix_dropped``).
        """
        if not _finite((lat_rad, lon_rad, h_m)):
            return self._reject("non_finite", f"fix stamped {stamp_ns} ns")
        bisect.insort(self._fixes, (int(stamp_ns), float(lat_rad), float(lon_rad), float(h_m)))
        if len(self._fixes) > FIXES_KEEP:  # fixes far ahead of the IMU stream
            del self._fixes[0]
            if self.filter is not None:
                self.filter.summary.fix_dropped += 1
        return None

    def _fix_from_topic(self, e: int, t_s: float) -> list[tuple[float, ...]]:
        """The fixes stamped up to epoch time ``t_s`` [s] (taken from the list)."""
        t0_ns = self.imu_grid.stamp_ns(0) if self.grid else self._t0_ns
        n = bisect.bisect_right(self._fixes, (t0_ns + int(round(t_s * 1e9)) + 1,))
        due = [(lat, lon, h, (k - t0_ns) * 1e-9) for k, lat, lon, h in self._fixes[:n]]
        del self._fixes[:n]
        return due

    # -- input: encoder --------------------------------------------------------------------
    def push_encoder(self, stamp_ns: int, angles_rad: Sequence[float],
                     rates_rps: Sequence[float], frame_ids: tuple[str, str] | None = None,
                     axis_units: Sequence[Sequence[float]] | None = None) -> Reject | None:
        """Take one encoder reading (axis angles [rad] and rates [rad/s], outer to inner).

        ``frame_ids`` (``header.frame_id``, ``child_frame_id``) and ``axis_units`` are
        checked against the configuration when given.
        """
        cfg = self.cfg
        self.counters.received["encoder"] += 1
        if not cfg.rins:
            return None
        if frame_ids is not None and frame_ids != (cfg.body_frame_id, cfg.sensor_frame_id):
            return self._reject("wrong_frame_id", f"encoder frames {frame_ids[0]!r} -> "
                                f"{frame_ids[1]!r}, expected {cfg.body_frame_id!r} -> "
                                f"{cfg.sensor_frame_id!r}")
        if axis_units is not None and (
                len(axis_units) != cfg.n_axes or np.any(np.abs(
                    np.asarray(axis_units, dtype=float).reshape(-1, 3)
                    - cfg.axis_units) > 1e-9)):
            return self._reject("wrong_axes", f"encoder axes {[list(u) for u in axis_units]}, "
                                f"expected {cfg.axis_units.tolist()}")
        if len(angles_rad) != cfg.n_axes or len(rates_rps) != cfg.n_axes:
            return self._reject("wrong_axes", f"encoder reading with {len(angles_rad)} "
                                f"angle(s), expected {cfg.n_axes}")
        if not _finite(angles_rad, rates_rps):
            return self._reject("non_finite", f"encoder reading stamped {stamp_ns} ns")
        if self.grid:
            j = self.enc_grid.index(stamp_ns)
            if j is None:
                return self._reject("off_grid", f"encoder stamp {stamp_ns} ns is not on the "
                                    f"grid epoch + j / {cfg.encoder_rate_hz:g} Hz")
            if not 0 <= j < int(cfg.n_encoder or 0):
                return self._reject("out_of_range", f"encoder reading {j} is outside "
                                    f"0..{int(cfg.n_encoder or 0) - 1}")
            if j in self._e_held or j == self._e_front:
                return self._reject("duplicate_stamp", f"encoder reading {j} received twice")
            if j < self._e_front:
                return self._reject("time_backwards", f"encoder reading {j} after reading "
                                    f"{self._e_front}")
            if self._e_front >= 0 and (j - self._e_front) * self.dt_enc > cfg.max_encoder_gap_s:
                return self._gap_reject((j - self._e_front) * self.dt_enc, f"reading {j}")
            if j == self._e_front + 1:
                self._accept_encoder(j * self.dt_enc, angles_rad, rates_rps, j)
                while self._e_front + 1 in self._e_held:
                    jj = self._e_front + 1
                    self._accept_encoder(jj * self.dt_enc, *self._e_held.pop(jj), jj)
            else:
                self._e_held[j] = (angles_rad, rates_rps)
            return None
        if self._e_front_ns is not None:
            if stamp_ns == self._e_front_ns:
                return self._reject("duplicate_stamp", f"encoder reading stamped {stamp_ns} "
                                    "ns received twice")
            if stamp_ns < self._e_front_ns:
                return self._reject("time_backwards", f"encoder stamp {stamp_ns} ns is older "
                                    f"than the last one ({self._e_front_ns} ns)")
            gap = (stamp_ns - self._e_front_ns) * 1e-9
            if gap > cfg.max_encoder_gap_s:
                return self._gap_reject(gap, f"stamp {stamp_ns} ns")
        self._e_front_ns = int(stamp_ns)
        self._accept_encoder(None, angles_rad, rates_rps, int(stamp_ns))
        return None

    def push_joint_state(self, stamp_ns: int, names: Sequence[str],
                         positions: Sequence[float], velocities: Sequence[float]
                         ) -> Reject | None:
        """Take one ``sensor_msgs/JointState`` (``nav.encoder_source: joint_states``).

        The table's joints (``nav.table_joint_names``) are picked by name and pushed as an
        encoder reading (:class:`rins_nav.core.inputs.JointMap`).
        """
        if not self.cfg.rins:
            self.counters.received["encoder"] += 1
            return None
        got = self._joints.reading(stamp_ns, names, positions, velocities)
        if isinstance(got[0], str):
            self.counters.received["encoder"] += 1
            return self._reject(*got)  # type: ignore[arg-type]
        return self.push_encoder(stamp_ns, got[0], got[1])  # type: ignore[arg-type]

    def push_encoder_block(self, t_rel_s: FloatArray, angles_rad: FloatArray,
                           rates_rps: FloatArray) -> None:
        """Take consecutive grid readings ``j = front + 1, ...`` at times ``j * dt_enc``.

        ``t_rel_s`` are the readings' times since the start (the caller's ``j * dt_enc``).
        """
        if not self.cfg.rins:
            return
        a = np.asarray(angles_rad, dtype=float).reshape(-1, self.cfg.n_axes)
        r = np.asarray(rates_rps, dtype=float).reshape(-1, self.cfg.n_axes)
        t = np.asarray(t_rel_s, dtype=float).reshape(-1)
        if t.shape[0] == 0:
            return
        self.counters.received["encoder"] += int(t.shape[0])
        self._flush_encoder()
        un = self._unwrap_block(t, a, r)
        self._track.append(t, un, r)
        self._dirty = True
        self._e_front += int(t.shape[0])
        self._e_front_t = float(t[-1])
        self._maybe_start()

    # -- input: truth ----------------------------------------------------------------------
    def push_truth(self, stamp_ns: int, C_nb: ArrayLike, v_n: ArrayLike, lat_rad: float,
                   lon_rad: float, h_m: float) -> Reject | None:
        """Take the true state at an IMU stamp (body-to-NED attitude, NED velocity, position).

        ``C_nb`` is the DCM, shape (3, 3), or its quaternion ``(w, x, y, z)``, shape (4,),
        which is turned into the DCM (:func:`rins_sim.world.frames.quat_to_dcm`) only for
        the truths that are kept (on the grid, those of output rows).
        """
        self.counters.received["truth"] += 1
        att = np.asarray(C_nb, dtype=float)
        v = np.asarray(v_n, dtype=float).reshape(3)
        if not (_finite(att.ravel().tolist(), v.tolist(), (lat_rad, lon_rad, h_m))):
            return self._reject("non_finite", f"truth stamped {stamp_ns} ns")
        if self.grid:
            k = self.imu_grid.index(stamp_ns)
            if k is None:
                return self._reject("off_grid", f"truth stamp {stamp_ns} ns is not on the "
                                    "IMU grid")
            if not 0 <= k <= int(self.cfg.n_imu or 0):
                return self._reject("out_of_range", f"truth {k} is outside "
                                    f"0..{self.cfg.n_imu}")
            if self._truth_seen[k % TRUTH_SEEN_WINDOW] == k:
                return self._reject("duplicate_stamp", f"truth {k} received twice")
            if k <= self._truth_max - TRUTH_SEEN_WINDOW:
                return self._reject("time_backwards", f"truth {k} arrived after truth "
                                    f"{self._truth_max}")
            self._truth_seen[k % TRUTH_SEEN_WINDOW] = k
            self._truth_max = max(self._truth_max, k)
            key = k
            if not self._is_row_index(k):
                return None  # not an output row
        else:
            key = int(stamp_ns)
        if key in self._truth:
            return self._reject("duplicate_stamp", f"truth stamped {stamp_ns} ns received "
                                "twice")
        C = frames.quat_to_dcm(att) if att.shape == (4,) else att.reshape(3, 3)
        self._truth[key] = (C, v, float(lat_rad), float(lon_rad), float(h_m))
        if len(self._truth) > TRUTH_BUFFER_MAX:
            self._truth.pop(next(iter(self._truth)))
        self._match_pending()
        return None

    # -- integration -----------------------------------------------------------------------
    def poll(self, now_ns: int = 0) -> int:
        """Integrate what can be integrated; give up holes older than ``max_wait_s``.

        Parameters
        ----------
        now_ns : int
            The caller's clock [ns] (wall time for a live node); only differences matter.

        Returns
        -------
        int
            Samples integrated by this call.
        """
        n = self._integrate(now_ns)
        if self.grid and not self.done and self._hole_expired(now_ns):
            n += self._integrate(now_ns)
        return n

    def take(self) -> list[Rows]:
        """States at the output rows integrated since the last call, in order (no errors)."""
        out, self._out = self._out, []
        return out

    def take_errors(self) -> list[Rows]:
        """Output rows whose truth became known since the last call, with their errors.

        Offline (``truth_at``) every row, in order; live, as the truth messages match.
        """
        out, self._out_err = self._out_err, []
        return out

    @property
    def has_output(self) -> bool:
        """Rows are waiting to be taken (:meth:`take`, :meth:`take_errors`)."""
        return bool(self._out or self._out_err)

    @property
    def waiting_for_truth(self) -> int:
        """Output rows integrated whose truth has not arrived (yet)."""
        return len(self._pending)

    # -- internals -------------------------------------------------------------------------
    def _reject(self, kind: str, detail: str) -> Reject:
        self.counters.rejected[kind] += 1
        return kind, detail

    def _gap_reject(self, gap_s: float, what: str) -> Reject:
        return self._reject("encoder_gap", f"encoder {what} is {gap_s:g} s after the last "
                            "accepted one (limit nav.max_encoder_gap_s = "
                            f"{self.cfg.max_encoder_gap_s:g} s)")

    def _accept_encoder(self, t: float | None, angles: Sequence[float],
                        rates: Sequence[float], key: int) -> None:
        self._e_new.append((key, angles, rates) if t is None else (t, angles, rates))
        self._dirty = True
        if self.grid:
            self._e_front = key
            self._e_front_t = float(t)
        self._maybe_start()

    def _encoder_time(self, key_or_t: float) -> float:
        """Time of a reading on the navigation's time base (stamps: since ``t0``)."""
        if self.grid:
            return float(key_or_t)
        return (int(key_or_t) - int(self._t0_ns or 0)) * 1e-9

    def _flush_encoder(self) -> None:
        """Move single readings into the arrays (unwrapped)."""
        if not self._e_new:
            return
        if not self.grid and self._t0_ns is None:
            return  # times need t0; kept until the first IMU sample arrives
        new, self._e_new = self._e_new, []
        t = np.array([self._encoder_time(x[0]) for x in new])
        a = np.array([x[1] for x in new], dtype=float).reshape(-1, self.cfg.n_axes)
        r = np.array([x[2] for x in new], dtype=float).reshape(-1, self.cfg.n_axes)
        un = self._unwrap_block(t, a, r)
        if not self.grid:
            prev = self._track.t[-1:] if len(self._track) else t[:1]
            self.counters.gaps["encoder"] += _gaps(np.diff(t, prepend=prev),
                                                   self.cfg.encoder_rate_hz)
        self._track.append(t, un, r)
        self._dirty = True
        if not self.grid:
            self._e_front_t = float(t[-1])

    def _unwrap_block(self, t: FloatArray, a: FloatArray, r: FloatArray) -> FloatArray:
        """Causal unwrapping: raw angle plus ``2 pi`` times the whole turns counted so far."""
        if self._e_raw_last is None:
            prev_t, prev_a, prev_r = t[:1], a[:1], r[:1]
        else:
            prev_t = self._track.t[-1:] if len(self._track) else t[:1]
            prev_a, prev_r = self._e_raw_last[None, :], self._e_rate_last[None, :]
        ta = np.concatenate([prev_t, t])
        aa = np.concatenate([prev_a, a])
        ra = np.concatenate([prev_r, r])
        d = np.diff(aa, axis=0)
        expect = 0.5 * (ra[1:] + ra[:-1]) * np.diff(ta)[:, None]
        steps = np.floor((expect - d) / TWO_PI + 0.5)
        self._e_raw_last = a[-1].copy()
        self._e_rate_last = r[-1].copy()
        if not np.any(steps) and not np.any(self._e_turns):
            return a
        turns = self._e_turns + np.cumsum(steps, axis=0)
        self._e_turns = turns[-1].copy()
        return a + TWO_PI * turns

    def _maybe_start(self) -> None:
        """Build the RINS navigator once the encoder brackets the start."""
        if self.navigator is not None:
            return
        if self.grid:
            n_enc = int(self.cfg.n_encoder or 0)
            if not (self._e_front >= 1 or (n_enc == 1 and self._e_front == 0)):
                return
        elif self._t0_ns is None:
            return
        self._flush_encoder()
        tr = self._track
        if len(tr) == 0 or not (tr.t[-1] > 0.0 or self._encoder_complete()):
            return
        a0, r0 = self._encoder_at(np.zeros(1))
        self._start(a0[0], r0[0])

    def _start(self, a0: FloatArray, r0: FloatArray | None) -> None:
        self.navigator = self.cfg.make_navigator(a0, r0, self._table_memo) if self.cfg.rins \
            else self.cfg.make_navigator()
        self.status = "running"
        ini = self.cfg.initial
        if self.grid:
            key, stamp, t = 0, self.imu_grid.stamp_ns(0), self.imu_grid.time_s(0)
            is_row = True  # k = 0 is always a row
        else:
            key = stamp = int(self._t0_ns or 0)
            t = stamp * 1e-9
            is_row = True
            self._next_out_t = self._out_period
        fe = fc = None
        if self.cfg.filter is not None:
            aiding = self.cfg.aiding or Aiding()
            if self.cfg.filter.fix_source == "topic":
                aiding = Aiding(fix=self._fix_from_topic, velocity=aiding.velocity)
            self.filter = ErrorStateFilter(self.cfg.filter, aiding,
                                           self.cfg.axis_units if self.cfg.rins
                                           else np.zeros((0, 3)),
                                           instantaneous=self.cfg.samples == "instantaneous")
            fe, fc = self.filter.estimates()[None], self.filter.P[None].copy()
        if is_row:
            self._emit(Rows(np.array([key]), np.array([stamp]), np.array([t]),
                            np.zeros(1, dtype=np.int64), ini.C_nb[None], ini.v_n[None],
                            np.array([ini.lat_rad]), np.array([ini.lon_rad]),
                            np.array([ini.h_m]), None, fe, fc))

    def _encoder_complete(self) -> bool:
        return self.grid and self._e_front == int(self.cfg.n_encoder or 0) - 1

    def _encoder_at(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Encoder angles and rates at times ``t`` from the readings around each."""
        tr = self._track
        te = tr.t
        lo = max(0, int(np.searchsorted(te, t[0], side="right")) - 2)
        if self._table_memo is not None:  # the same readings for every run of a cell
            return self._table_memo.interpolate(te[lo:], tr.a[lo:], tr.r[lo:], t)
        return interpolate_encoder(te[lo:], tr.a[lo:], tr.r[lo:], t, unwrap=False)

    def _collect(self) -> None:
        """Single samples ready in order -> arrays (stamps: held samples in stamp order)."""
        if not self.grid and self._held:
            for key in sorted(self._held):
                self._one.append((key, *self._held.pop(key)))
        if not self._one:
            return
        one, self._one = self._one, []
        self._ready_key.append(np.array([s[0] for s in one], dtype=np.int64))
        self._ready_t.append(np.array([s[1] for s in one]))
        self._ready_w.append(np.array([s[2] for s in one], dtype=float).reshape(-1, 3))
        self._ready_f.append(np.array([s[3] for s in one], dtype=float).reshape(-1, 3))
        self._ready_recv.append(np.array([s[4] for s in one], dtype=np.int64))

    def _integrate(self, now_ns: int) -> int:
        if not self._dirty:
            return 0
        self._dirty = False
        if self.navigator is None:
            self._maybe_start()
            if self.navigator is None:
                return 0
        self._collect()
        if not self._ready_key:
            return 0
        keys = np.concatenate(self._ready_key)
        t = np.concatenate(self._ready_t)
        w = np.concatenate(self._ready_w)
        f = np.concatenate(self._ready_f)
        recv = np.concatenate(self._ready_recv)
        m = keys.shape[0]
        if self.cfg.rins:
            self._flush_encoder()
            if not self._encoder_complete():
                m = int(np.searchsorted(t, self._e_front_t, side="left"))
        rest = (keys[m:], t[m:], w[m:], f[m:], recv[m:])
        if self.grid:
            self._ready_key, self._ready_t, self._ready_w, self._ready_f, self._ready_recv = (
                [x] if x.shape[0] else [] for x in rest)
        else:  # stamps: wait in the held set, where an older late sample may still join
            self._ready_key, self._ready_t, self._ready_w, self._ready_f = [], [], [], []
            self._ready_recv = []
            for i in range(m, keys.shape[0]):
                self._held[int(keys[i])] = (float(t[i]), w[i], f[i], int(recv[i]))
        if m == 0:
            return 0
        keys, t, w, f, recv = keys[:m], t[:m], w[:m], f[:m], recv[:m]
        nav = self.navigator
        nav_t_before = nav.t_s
        ang = rat = None
        if self.cfg.rins:
            ang, rat = self._encoder_at(t)
            self._track.drop_before(int(np.searchsorted(self._track.t, t[-1], side="right"))
                                    - 2)
        if not self.start_check.done:
            self.start_check.add(t, f, ang)
        snap = est = cov = None
        # grid: the output rows are known from the indices; without a filter the navigator
        # writes the solution at those samples only (``at``: positions in ``states``)
        pick = np.nonzero(self._is_row(keys))[0] if self.grid else None
        at = pick
        if self.filter is not None:
            states, snap, est, cov = self.filter.process(nav, t, w, f, ang, rat)
        else:
            if self.cfg.rins:
                states = nav.update_rates(t, w, f, ang, rat, rows=pick)
            else:
                states = nav.update_rates(t, w, f, rows=pick)
            if pick is not None:
                at = np.arange(pick.shape[0])
        first_count = self.counters.integrated
        self.counters.integrated += m
        if not self.grid:
            self.counters.gaps["imu"] += _gaps(np.diff(t, prepend=nav_t_before),
                                               self.cfg.imu_rate_hz)
        self._last_key = int(keys[-1])
        if now_ns:
            self.latencies_ns.extend(now_ns - recv[recv > 0])
        # output rows
        if pick is not None:
            stamps = np.array([self.imu_grid.stamp_ns(int(k)) for k in keys[pick]],
                              dtype=np.int64)
            t_abs = self.cfg.epoch_s + keys[pick] * self.dt
        else:
            pick_l = []
            for i, ti in enumerate(t.tolist()):
                if ti >= self._next_out_t - 1e-9 * self._out_period:
                    pick_l.append(i)
                    self._next_out_t = (math.floor(ti / self._out_period + 1e-9) + 1) * \
                        self._out_period
            pick = at = np.array(pick_l, dtype=np.int64)
            stamps = keys[pick]
            t_abs = stamps * 1e-9
        if pick.shape[0]:
            fe = fc = None
            if snap is not None and est is not None and cov is not None:
                fe, fc = est[snap[pick]], cov[snap[pick]]
            self._emit(Rows(keys[pick], stamps, t_abs, first_count + pick + 1,
                            states.C_nb[at], states.v_n[at], states.lat_rad[at],
                            states.lon_rad[at], states.h_m[at], None, fe, fc))
        if self.grid and self.done:
            self.status = "done"
        if not self.grid:  # truth of integrated samples that are not rows is not needed
            last = self._last_key
            for key in [key for key in self._truth if key <= last and key not in self._pending]:
                del self._truth[key]
        return m

    def _is_row(self, k: Int64Array) -> NDArray[np.bool_]:
        """Grid: which samples ``k`` (ascending) are rows (output indices and the last).

        Computed from the index (:func:`output_rows`), so a run of any length costs no
        memory for its row list.
        """
        return output_rows(k, int(self.cfg.n_imu or 0), self._step, last=True)

    def _is_row_index(self, k: int) -> bool:
        """:meth:`_is_row` of one sample index (the same arithmetic in Python floats)."""
        n = int(self.cfg.n_imu or 0)
        if k == n:
            return True
        j0 = round(k / self._step)
        return any(0 <= j <= self._j_max and min(round(j * self._step), n) == k
                   for j in (j0 - 1, j0, j0 + 1))

    def _emit(self, rows: Rows) -> None:
        self.counters.rows += len(rows)
        self._out.append(rows)
        if self._truth_at is not None:
            self._out_err.append(self._with_errors(rows, self._truth_at(rows.key)))
            return
        for i in range(len(rows)):
            self._pending[int(rows.key[i])] = rows.at(slice(i, i + 1))
        self._match_pending()
        while len(self._pending) > PENDING_ROWS_MAX:  # no truth for them: errors unknown
            self._pending.pop(next(iter(self._pending)))
            self.counters.rows_without_truth += 1

    def _match_pending(self) -> None:
        """Rows whose truth has arrived get their errors and are emitted (in row order)."""
        if not self._pending or not self._truth:
            return
        ready = [k for k in self._pending if k in self._truth]
        if not ready:
            return
        rows = Rows.concatenate([self._pending.pop(k) for k in ready])
        tr = [self._truth.pop(k) for k in ready]
        truth = (np.array([x[0] for x in tr]), np.array([x[1] for x in tr]),
                 np.array([x[2] for x in tr]), np.array([x[3] for x in tr]),
                 np.array([x[4] for x in tr]))
        self._out_err.append(self._with_errors(rows, truth))

    def _with_errors(self, rows: Rows, truth: tuple[Any, ...]) -> Rows:
        C_t, v_t, lat_t, lon_t, h_t = truth
        err = nav_errors(rows.t_s, C_t, v_t, lat_t, lon_t, h_t, rows.C_nb, rows.v_n,
                         rows.lat_rad, rows.lon_rad, rows.h_m)
        self.counters.error_rows += len(rows)
        return rows.with_errors(err)

    def _hole_expired(self, now_ns: int) -> bool:
        """Grid: a hole waited for ``max_wait_s``; going on without it. True if so."""
        hole = ""
        if self.navigator is not None and self._held and not self._one and not self._ready_key:
            hole = "imu"
        elif self.cfg.rins and self._e_held:
            hole = "encoder"
        if not hole:
            self._blocked_since = None
            return False
        if self._blocked_since is None or self._blocked_on != hole:
            self._blocked_since, self._blocked_on = now_ns, hole
            return False
        if now_ns - self._blocked_since < self.cfg.max_wait_s * 1e9:
            return False
        self._blocked_since = None
        if hole == "imu":
            k_next = min(self._held)
            self.counters.gave_up["imu_missing"] += k_next - self._next_key
            # sample k_next covers (t_last, t_k_next]; the missing ones count as done
            self._dirty = True
            self._next_key = k_next
            while self._next_key in self._held:
                kk = self._next_key
                self._one.append((kk, *self._held.pop(kk)))
                self._next_key = kk + 1
            self.hole_note = (f"IMU samples {self._last_key + 1}..{k_next - 1} missing for "
                              f"{self.cfg.max_wait_s:g} s: going on without them (sample "
                              f"{k_next} covers the longer interval)")
        else:
            j_next = min(self._e_held)
            self.counters.gave_up["encoder_missing"] += j_next - self._e_front - 1
            self.hole_note = (f"encoder readings {self._e_front + 1}..{j_next - 1} missing "
                              f"for {self.cfg.max_wait_s:g} s: interpolating across them")
            self._accept_encoder(j_next * self.dt_enc, *self._e_held.pop(j_next), j_next)
            while self._e_front + 1 in self._e_held:
                jj = self._e_front + 1
                self._accept_encoder(jj * self.dt_enc, *self._e_held.pop(jj), jj)
        return True

    hole_note = ""
    """What the last given-up hole was (the node logs it)."""

    def latency_percentiles_ms(self) -> tuple[float, float, float]:
        """p50, p99 and max of the per-sample latency (receipt to integration) [ms]."""
        if not self.latencies_ns:
            return (math.nan, math.nan, math.nan)
        a = self.latencies_ns.values() / 1e6
        p50, p99 = np.percentile(a, [50.0, 99.0])
        return float(p50), float(p99), float(a.max())

    @property
    def encoder_front(self) -> int:
        """The last accepted encoder reading: grid index, or stamp [ns] (-1 before any)."""
        if self.grid:
            return self._e_front
        return -1 if self._e_front_ns is None else self._e_front_ns

    @property
    def encoder_complete(self) -> bool:
        """Every encoder reading of the run has been accepted (grid)."""
        return self._encoder_complete()

    @property
    def truth_max(self) -> int:
        """Largest truth sample index received (grid; -1 before any)."""
        return self._truth_max


def _gaps(dt_s: FloatArray, rate_hz: float) -> int:
    """Samples missing at a nominal rate in intervals ``dt_s`` (longer than 1.5 periods)."""
    n = np.rint(dt_s * rate_hz)
    return int(np.sum(np.where(dt_s * rate_hz > 1.5, n - 1.0, 0.0)))


def _finite(*values: Sequence[float]) -> bool:
    return all(math.isfinite(x) for seq in values for x in seq)
