"""Navigating a recording that rins did not make: ``rins replay BAG --offline --params HW``.

A bag written by any rosbag2 tool (``ros2 bag record`` from a driver, a logger, a script;
MCAP, or sqlite3 where rosbags reads it) that holds ``sensor_msgs/Imu`` is navigated with
the hardware parameters of the navigation node (``nav.time_base: stamps``,
``nav.config_source: parameters``, ``nav.initial_state: parameters``; docs/hardware.md):
the messages go, one by one and in the order they were logged (received), into the one
streaming navigator (:class:`rins_nav.core.stream.StreamNavigator`) that the live
``nav_node`` feeds from its subscriptions, so the solution equals the live node's on the same
messages, bit for bit.

Topics (:func:`choose_topics`): the IMU (``--imu-topic``, default the bag's only
``sensor_msgs/Imu``); for ``nav.mode: rins`` the table (``rins_msgs/EncoderReading``, or
``sensor_msgs/JointState`` with ``nav.encoder_source: joint_states``); for ``nav.filter:
ekf`` with ``nav.fix_source: topic`` the fixes (``sensor_msgs/NavSatFix``); optionally a
reference solution (``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped`` or
``sensor_msgs/NavSatFix``, ``--reference``) to measure the errors against.

Outputs (:class:`RecordingOutputs`), in ``DIR`` for a bag with one IMU:

* ``solution.csv``: one row per output stamp, ``t_s`` (since the first IMU stamp), WGS-84
  position, NED velocity, roll, pitch and yaw of the body (FRD) in NED (yaw clockwise from
  north), then, with the filter, the 1-sigma of the position, velocity and attitude
  (:data:`SOLUTION_COLUMNS`, :data:`SIGMA_COLUMNS`);
* ``filter.csv`` with the filter (``rins sim``'s columns);
* ``errors.csv`` with a reference: the errors of the solution at the output rows that the
  reference brackets (``rins sim``'s columns; the reference interpolated linearly in time,
  its attitude along the great circle), ``nan`` where the reference has no such quantity;
* ``summary.json``: the source, the counters, the final solution, the alignment (with
  ``nav.align_s``), the filter's final state, the warnings, the parameters.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import rins_nav
from rins_nav.bag import reader as rd
from rins_nav.bag.reader import Bag
from rins_nav.core import offline
from rins_nav.core.kalman import filter_summary
from rins_nav.core.nav_errors import NavErrors, nav_errors
from rins_nav.core.stream import Rows, StreamConfig, StreamNavigator
from rins_sim.errors import BagError, ConfigError
from rins_sim.world import enu, frames
from rins_sim.world.scenario import SECTIONS, Scenario

FloatArray = NDArray[np.float64]
Int64Array = NDArray[np.int64]

IMU_TYPE = "sensor_msgs/msg/Imu"
ENCODER_TYPES = {"reading": "rins_msgs/msg/EncoderReading", "joint_states": rd.JOINT_STATE_TYPE}
REFERENCE_TYPES = (*rd.POSE_TYPES, rd.FIX_TYPE)

SOLUTION_FILE = "solution.csv"
SOLUTION_COLUMNS = ("t_s", "lat_deg", "lon_deg", "h_m", "vn_mps", "ve_mps", "vd_mps",
                    "roll_deg", "pitch_deg", "yaw_deg")
"""The columns of ``solution.csv``."""
SIGMA_COLUMNS = ("sigma_n_m", "sigma_e_m", "sigma_d_m", "sigma_vn_mps", "sigma_ve_mps",
                 "sigma_vd_mps", "sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg")
"""The filter's 1-sigma columns after :data:`SOLUTION_COLUMNS` (``nav.filter: ekf``)."""

POLL_EVERY = 2000
"""Messages pushed between two integrations (the rows do not depend on it)."""

HARDWARE = (("time_base", "stamps"), ("config_source", "parameters"),
            ("initial_state", "parameters"))
"""The navigation parameters of a recording (the node on hardware topics)."""


def is_recording_scenario(scenario: Scenario) -> bool:
    """The scenario navigates measured stamps (``nav.time_base: stamps``)."""
    return scenario.nav.time_base == "stamps"


def check_recording_scenario(scenario: Scenario) -> None:
    """Refuse a scenario that is not the hardware navigation.

    Raises
    ------
    ConfigError
        Naming the parameter and the value a recording needs.
    """
    for name, want in HARDWARE:
        got = getattr(scenario.nav, name)
        if got != want:
            raise ConfigError(
                f"nav.{name}: {got!r}; a recording is navigated as the node on hardware topics "
                f"navigates a driver: nav.time_base 'stamps', nav.config_source 'parameters', "
                f"nav.initial_state 'parameters' (docs/hardware.md, config/hardware_example.yaml)")


# ---------------------------------------------------------------------------------------------
# topics


@dataclass(frozen=True)
class RecordingTopics:
    """The topics of a recording the navigation reads.

    Attributes
    ----------
    imu : str
    encoder : str or None
        The table (``nav.mode: rins``).
    encoder_type : str or None
    fix : str or None
        Position fixes for the filter.
    reference : str or None
        A reference solution.
    reference_type : str or None
    other_imu : tuple of str
        IMU topics of the bag that are not navigated.
    """

    imu: str
    encoder: str | None = None
    encoder_type: str | None = None
    fix: str | None = None
    reference: str | None = None
    reference_type: str | None = None
    other_imu: tuple[str, ...] = ()


def _listing(bag: Bag) -> str:
    return ", ".join(f"{t} ({i.msgtype})" for t, i in bag.topics.items()) or "no topics"


def _one(bag: Bag, given: str | None, types: Sequence[str], option: str, what: str,
         exclude: Sequence[str] = ()) -> str | None:
    """The topic given (checked) or the bag's only one of ``types``; None if none."""
    if given is not None:
        info = bag.topics.get(given)
        if info is None:
            raise BagError(f"{bag.path}: {option} {given}: no such topic; the bag has "
                           f"{_listing(bag)}")
        if info.msgtype not in types:
            raise BagError(f"{bag.path}: {option} {given} is {info.msgtype}; {what} is "
                           f"{' or '.join(types)}")
        bag.require(given)
        return given
    have = [t for t in rd.topics_of_type(bag, *types) if t not in exclude]
    if len(have) > 1:
        raise BagError(f"{bag.path}: {len(have)} {what} topics ({', '.join(have)}): choose "
                       f"one with {option}")
    return have[0] if have else None


def choose_topics(bag: Bag, scenario: Scenario, *, imu: str | None = None,
                  encoder: str | None = None, fix: str | None = None,
                  reference: str | None = None) -> RecordingTopics:
    """The topics to navigate (module docstring); each refusal is one line.

    Raises
    ------
    BagError
        No IMU topic, several where one is needed and none was chosen, a chosen topic that
        is missing or of another type, a RINS without its table.
    ConfigError
        A topic chosen that the parameters do not use.
    """
    nav = scenario.nav
    imu_topic = _one(bag, imu, (IMU_TYPE,), "--imu-topic", "an IMU (sensor_msgs/msg/Imu)")
    if imu_topic is None:
        raise BagError(f"{bag.path}: no IMU topic (sensor_msgs/msg/Imu); the bag has "
                       f"{_listing(bag)}")
    others = tuple(t for t in rd.topics_of_type(bag, IMU_TYPE) if t != imu_topic)
    enc_topic = enc_type = None
    if nav.mode == "rins":
        enc_type = ENCODER_TYPES[nav.encoder_source]
        enc_topic = _one(bag, encoder, (enc_type,), "--encoder-topic",
                         f"the table's angles ({enc_type}, nav.encoder_source "
                         f"{nav.encoder_source!r})")
        if enc_topic is None:
            other = ENCODER_TYPES["joint_states" if nav.encoder_source == "reading"
                                  else "reading"]
            hint = (f"; it has {other} topics: set nav.encoder_source "
                    f"{'joint_states' if nav.encoder_source == 'reading' else 'reading'}"
                    if rd.topics_of_type(bag, other) else "")
            raise BagError(f"{bag.path}: nav.mode 'rins' needs the table's angles, a {enc_type} "
                           f"topic (nav.encoder_source {nav.encoder_source!r}), and the bag has "
                           f"none ({_listing(bag)}){hint}; an IMU fixed to the body is "
                           "nav.mode 'cins'")
    elif encoder is not None:
        raise ConfigError(f"--encoder-topic {encoder}: nav.mode is 'cins' (the IMU fixed to the "
                          "body): no table to read")
    ref_topic = ref_type = None
    if reference is not None:
        ref_topic = _one(bag, reference, REFERENCE_TYPES, "--reference",
                         "a reference solution")
        ref_type = bag.topics[reference].msgtype
    fix_topic = None
    wants_fix = nav.filter == "ekf" and nav.fix_source == "topic" and nav.fix_rate_hz > 0.0
    if wants_fix:
        fix_topic = _one(bag, fix, (rd.FIX_TYPE,), "--fix-topic",
                         "a position fix (sensor_msgs/msg/NavSatFix)",
                         exclude=(ref_topic,) if ref_topic else ())
        if fix_topic is None:
            raise BagError(f"{bag.path}: nav.fix_source 'topic' with nav.fix_rate_hz "
                           f"{nav.fix_rate_hz:g} needs sensor_msgs/msg/NavSatFix fixes, and the "
                           f"bag has none ({_listing(bag)})")
    elif fix is not None:
        raise ConfigError(f"--fix-topic {fix}: the fixes are used by the filter with "
                          "nav.filter 'ekf', nav.fix_source 'topic' and nav.fix_rate_hz > 0.0")
    return RecordingTopics(imu_topic, enc_topic, enc_type, fix_topic, ref_topic, ref_type,
                           others)


# ---------------------------------------------------------------------------------------------
# the recorded streams


@dataclass(frozen=True, eq=False)
class Recording:
    """The streams of a recording that the navigation reads, with their log times."""

    topics: RecordingTopics
    imu: rd.ImuColumns
    encoder: rd.EncoderColumns | rd.JointStateColumns | None
    fixes: rd.FixColumns | None
    reference: Reference | None

    @property
    def t0_ns(self) -> int:
        """The first IMU stamp [ns] (the initial state)."""
        return int(self.imu.t_ns.min())


def read_recording(bag: Bag, scenario: Scenario, topics: RecordingTopics,
                   reference_origin: tuple[float, float, float] | None = None) -> Recording:
    """Read the streams of :func:`choose_topics`.

    Parameters
    ----------
    reference_origin : (lat_deg, lon_deg, h_m), optional
        Origin of the local ENU frame of an Odometry or PoseStamped reference (REP 105);
        default the navigation's initial position (that of rins's own ``nav/odometry``).

    Raises
    ------
    BagError
        A damaged topic, an IMU frame id other than ``shared.sensor_frame_id``, encoder
        readings of other table axes.
    """
    cfg_axes = StreamConfig.from_scenario(scenario).axis_units
    imu = rd.read_imu(bag, topics.imu)
    want = scenario.world.sensor_frame_id
    if imu.frame_id != want:
        raise BagError(f"{bag.path}: {topics.imu}: header.frame_id is {imu.frame_id!r}, but "
                       f"shared.sensor_frame_id is {want!r}: set shared.sensor_frame_id to the "
                       "frame the driver stamps (the navigation node rejects other frames)")
    enc: rd.EncoderColumns | rd.JointStateColumns | None = None
    if topics.encoder is not None:
        if topics.encoder_type == rd.JOINT_STATE_TYPE:
            enc = rd.read_joint_states(bag, topics.encoder)
        else:
            enc = rd.read_encoder(bag, topics.encoder)
            got = np.asarray(enc.axis_units, dtype=float).reshape(-1, 3)
            if got.shape != cfg_axes.shape or np.any(np.abs(got - cfg_axes) > 1e-9):
                raise BagError(f"{bag.path}: {topics.encoder}: table axes {got.tolist()}, but "
                               f"nav.table_axes {scenario.nav.table_axes!r} gives "
                               f"{cfg_axes.tolist()}")
    fixes = rd.read_fixes(bag, topics.fix) if topics.fix is not None else None
    ref = None
    if topics.reference is not None:
        nv = scenario.nav
        origin = reference_origin or (nv.initial_latitude_deg, nv.initial_longitude_deg,
                                      nv.initial_height_m)
        ref = read_reference(bag, topics.reference, origin)
    return Recording(topics, imu, enc, fixes, ref)


# ---------------------------------------------------------------------------------------------
# the reference


@dataclass(frozen=True, eq=False)
class Reference:
    """A reference solution: WGS-84 position, and where known NED velocity and attitude.

    Attributes
    ----------
    topic : str
    t_ns : ndarray of int64, shape (m,)
        Stamps, ascending.
    lat_rad, lon_rad, h_m : ndarray, shape (m,)
    v_n : ndarray, shape (m, 3), or None
    C_nb : ndarray, shape (m, 3, 3), or None
    """

    topic: str
    t_ns: Int64Array
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray
    v_n: FloatArray | None
    C_nb: FloatArray | None

    def at(self, stamps_ns: Int64Array) -> tuple[NDArray[np.bool_], tuple[Any, ...]]:
        """The reference at some stamps, where two samples bracket them.

        A stamp is covered when it falls between two reference samples no more than twice
        the median reference interval apart (or on a sample). Position and velocity are
        interpolated linearly in time, the attitude along the rotation between the two.

        Returns
        -------
        covered : ndarray of bool, shape (n,)
        values : (C_nb or None, v_n or None, lat_rad, lon_rad, h_m) at the covered stamps
        """
        t = self.t_ns
        s = np.asarray(stamps_ns, dtype=np.int64)
        if t.shape[0] == 0:
            return np.zeros(s.shape[0], dtype=bool), (None, None, *(np.zeros(0),) * 3)
        hi = np.clip(np.searchsorted(t, s, side="left"), 0, t.shape[0] - 1)
        exact = t[hi] == s
        lo = np.clip(hi - 1, 0, t.shape[0] - 1)
        gap = np.median(np.diff(t)) if t.shape[0] > 1 else 0
        inside = (t[lo] < s) & (s < t[hi]) & ((t[hi] - t[lo]) <= 2 * gap)
        covered = exact | inside
        lo = np.where(exact, hi, lo)[covered]
        hi = hi[covered]
        span = (t[hi] - t[lo]).astype(float)
        a = np.where(span > 0, (s[covered] - t[lo]) / np.where(span > 0, span, 1.0), 0.0)

        def lerp(x: FloatArray) -> FloatArray:
            aa = a.reshape((-1,) + (1,) * (x.ndim - 1))
            return x[lo] + aa * (x[hi] - x[lo])

        C = None
        if self.C_nb is not None:
            d = frames.dcm_to_rotvec(self.C_nb[hi] @ np.swapaxes(self.C_nb[lo], -1, -2))
            C = frames.rotvec_to_dcm(a[:, None] * d) @ self.C_nb[lo]
        v = lerp(self.v_n) if self.v_n is not None else None
        return covered, (C, v, lerp(self.lat_rad), lerp(self.lon_rad), lerp(self.h_m))


def read_reference(bag: Bag, topic: str, origin: tuple[float, float, float]) -> Reference:
    """A reference topic as WGS-84 positions (and velocity, attitude where it has them).

    Odometry and PoseStamped poses are REP 105: the body (FLU) in a local ENU frame whose
    origin is ``origin`` (lat_deg, lon_deg, h_m); an Odometry's twist is in its child (body)
    frame. NavSatFix gives the position only (messages without a fix are skipped).

    Raises
    ------
    BagError
    """
    msgtype = bag.topics[topic].msgtype
    if msgtype == rd.FIX_TYPE:
        fx = rd.read_fixes(bag, topic)
        keep = fx.status >= 0
        order = np.argsort(fx.t_ns[keep], kind="stable")
        return Reference(topic, fx.t_ns[keep][order], fx.lat_rad[keep][order],
                         fx.lon_rad[keep][order], fx.h_m[keep][order], None, None)
    poses = rd.read_poses(bag, topic)
    q = poses.q_xyzw[:, [3, 0, 1, 2]]
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(~np.isfinite(norm) | (np.abs(norm - 1.0) > 1e-3))
    if bad.size:
        raise BagError(f"{bag.path}: {topic} message {bad[0] + 1}: the orientation is not a "
                       "unit quaternion")
    local = enu.LocalEnu(math.radians(origin[0]), math.radians(origin[1]), float(origin[2]))
    C_lf = frames.quat_to_dcm(q / norm[:, None])
    C_nb, lat, lon, h = local.ned_from_odometry_pose(poses.p, C_lf)
    v_n = enu.velocity_ned(C_nb, poses.v_child) if poses.v_child is not None else None
    order = np.argsort(poses.t_ns, kind="stable")
    return Reference(topic, poses.t_ns[order], lat[order], lon[order], h[order],
                     None if v_n is None else v_n[order], C_nb[order])


# ---------------------------------------------------------------------------------------------
# navigation


@dataclass
class RecordingResult:
    """What :func:`navigate_recording` did.

    Attributes
    ----------
    core : StreamNavigator
        The navigator after the last message (counters, filter).
    rows : int
        Output rows.
    final : Rows
        The last output row.
    warnings : list of str
        One-line warnings (the start-up plausibility check).
    error_rows : int
        Rows with errors against the reference.
    final_error : NavErrors or None
        The errors of the last row the reference covers.
    max_abs : dict
        Largest absolute error of each quantity (summary keys; with a reference).
    alignment : dict or None
        The attitude at the end of the coarse alignment (``nav.align_s``).
    timing_s : dict
    """

    core: StreamNavigator
    rows: int = 0
    final: Rows | None = None
    warnings: list[str] = field(default_factory=list)
    error_rows: int = 0
    final_error: NavErrors | None = None
    max_abs: dict[str, list[float]] = field(default_factory=dict)
    alignment: dict[str, float] | None = None
    timing_s: dict[str, float] = field(default_factory=dict)


RowsFn = Callable[[Rows], None]


def feed(core: StreamNavigator, rec: Recording, on_rows: RowsFn,
         poll_every: int = POLL_EVERY) -> None:
    """Push every message of a recording into the navigator in log (arrival) order.

    As the node does: one message at a time, IMU samples with their stamps, the table's
    readings (or joint states), fixes (an integration before each fix, so that a fix meets
    the filter after the samples logged before it, as it would live). Rows go to
    ``on_rows`` as they are integrated.
    """
    imu = rec.imu
    n_imu = imu.t_ns.shape[0]
    logs = [imu.log_ns if imu.log_ns is not None else imu.t_ns]
    kinds = [np.full(n_imu, 1, dtype=np.int64)]
    enc = rec.encoder
    if enc is not None:
        e_log = enc.log_ns if enc.log_ns is not None else enc.t_ns
        logs.append(e_log)
        kinds.append(np.full(e_log.shape[0], 0, dtype=np.int64))
    fx = rec.fixes
    if fx is not None:
        logs.append(fx.log_ns)
        kinds.append(np.full(fx.log_ns.shape[0], 2, dtype=np.int64))
    log = np.concatenate(logs)
    kind = np.concatenate(kinds)
    index = np.concatenate([np.arange(x.shape[0]) for x in logs])
    order = np.lexsort((kind, log))  # log time; a tie: the table before the IMU
    t_imu = imu.t_ns.tolist()
    w = imu.omega_is_s.tolist()
    f = imu.f_s.tolist()

    def flush() -> None:
        core.poll()
        for rows in core.take():
            on_rows(rows)

    pushed = 0
    for e_kind, i in zip(kind[order].tolist(), index[order].tolist(), strict=True):
        if e_kind == 1:
            core.push_imu(t_imu[i], w[i], f[i])
        elif e_kind == 0:
            if isinstance(enc, rd.JointStateColumns):
                core.push_joint_state(int(enc.t_ns[i]), enc.names[i], enc.positions[i],
                                      enc.velocities[i])
            else:
                assert isinstance(enc, rd.EncoderColumns)
                core.push_encoder(int(enc.t_ns[i]), enc.angles_rad[i].tolist(),
                                  enc.rates_rps[i].tolist())
        else:
            assert fx is not None
            if fx.status[i] < 0:  # STATUS_NO_FIX: not a fix (the node skips it too)
                continue
            flush()
            core.push_fix(int(fx.t_ns[i]), float(fx.lat_rad[i]), float(fx.lon_rad[i]),
                          float(fx.h_m[i]))
        pushed += 1
        if pushed % poll_every == 0:
            flush()
    flush()
    core.start_check.finish()


def navigate_recording(scenario: Scenario, rec: Recording, on_rows: RowsFn | None = None,
                       on_errors: Callable[[NavErrors], None] | None = None,
                       poll_every: int = POLL_EVERY) -> RecordingResult:
    """Navigate a recording (module docstring).

    Parameters
    ----------
    scenario : Scenario
        The hardware parameters (:func:`check_recording_scenario`).
    rec : Recording
    on_rows : callable, optional
        Called with each block of output rows.
    on_errors : callable, optional
        Called with the errors against the reference of each block of rows it covers.
    poll_every : int
        Messages between integrations (the result does not depend on it).

    Raises
    ------
    ConfigError
        For a scenario that is not the hardware navigation.
    """
    check_recording_scenario(scenario)
    t_start = time.perf_counter()
    cfg = StreamConfig.from_scenario(scenario)
    core = StreamNavigator(cfg)
    res = RecordingResult(core)
    max_abs = np.zeros((3, 3))
    keys = (("attitude_error_rad", "attitude_rad"), ("velocity_error_mps", "velocity_mps"),
            ("position_error_m", "position_m"))

    def rows_done(rows: Rows) -> None:
        res.rows += len(rows)
        res.final = rows.at(slice(-1, None))
        if on_rows is not None:
            on_rows(rows)
        if rec.reference is None:
            return
        covered, (C_t, v_t, lat_t, lon_t, h_t) = rec.reference.at(rows.stamp_ns)
        if not np.any(covered):
            return
        r = rows.at(covered)
        t_rel = (r.stamp_ns - rec.t0_ns) * 1e-9
        m = len(r)
        err = nav_errors(t_rel, C_t if C_t is not None else r.C_nb,
                         v_t if v_t is not None else r.v_n, lat_t, lon_t, h_t, r.C_nb, r.v_n,
                         r.lat_rad, r.lon_rad, r.h_m)
        nan = np.full((m, 3), np.nan)
        err = NavErrors(err.t_s, err.attitude_rad if C_t is not None else nan,
                        err.velocity_mps if v_t is not None else nan, err.position_m)
        res.error_rows += m
        res.final_error = err.at(slice(-1, None))
        for i, (_, attr) in enumerate(keys):
            vals = np.abs(getattr(err, attr))
            if np.all(np.isnan(vals)):
                max_abs[i] = np.nan
            else:
                max_abs[i] = np.fmax(max_abs[i], np.nanmax(vals, axis=0))
        if on_errors is not None:
            on_errors(err)

    feed(core, rec, rows_done, poll_every)
    if core.start_check.note:
        res.warnings.append(core.start_check.note)
    if rec.reference is not None and res.error_rows:
        res.max_abs = {key: [float(x) for x in max_abs[i]] for i, (key, _) in enumerate(keys)}
    flt = core.filter
    if flt is not None and flt.summary.aligned_at_s is not None:
        res.alignment = alignment_entry(flt.summary)
    res.timing_s["navigation"] = time.perf_counter() - t_start
    return res


def alignment_entry(summary: Any) -> dict[str, float] | None:
    """The ``alignment`` object of ``summary.json``.

    The attitude at the end of the coarse alignment and its 1-sigma (:func:`euler_sigmas` of
    the filter's covariance then).
    """
    C = getattr(summary, "aligned_C_nb", None)
    P = getattr(summary, "aligned_P_psi", None)
    if C is None or P is None:
        return None
    rpy = np.rad2deg(frames.dcm_to_euler(C))
    sig = np.rad2deg(euler_sigmas(C[None], P[None])[0])
    return {"t_s": float(summary.aligned_at_s), "roll_deg": float(rpy[0]),
            "pitch_deg": float(rpy[1]), "yaw_deg": float(rpy[2]),
            "sigma_roll_deg": float(sig[0]), "sigma_pitch_deg": float(sig[1]),
            "sigma_yaw_deg": float(sig[2])}


def euler_sigmas(C_nb: FloatArray, P_psi: FloatArray) -> FloatArray:
    """1-sigma of roll, pitch, yaw from the covariance of the attitude error ``psi`` [rad].

    ``C_est = exp([psi x]) C_nb`` is a rotation ``C_bn psi`` in the body frame, and the
    ZYX Euler angles change by ``W(roll, pitch) C_bn psi`` with ``W`` the matrix from body
    rates to Euler-angle rates.

    Parameters
    ----------
    C_nb : ndarray, shape (m, 3, 3)
    P_psi : ndarray, shape (m, 3, 3)

    Returns
    -------
    ndarray, shape (m, 3)
    """
    rpy = frames.dcm_to_euler(C_nb)
    r, p = rpy[:, 0], rpy[:, 1]
    sr, cr, tp, cp = np.sin(r), np.cos(r), np.tan(p), np.cos(p)
    W = np.zeros((C_nb.shape[0], 3, 3))
    W[:, 0, 0] = 1.0
    W[:, 0, 1] = sr * tp
    W[:, 0, 2] = cr * tp
    W[:, 1, 1] = cr
    W[:, 1, 2] = -sr
    W[:, 2, 1] = sr / cp
    W[:, 2, 2] = cr / cp
    J = W @ np.swapaxes(C_nb, -1, -2)
    cov = J @ P_psi @ np.swapaxes(J, -1, -2)
    return np.sqrt(np.maximum(np.diagonal(cov, axis1=-2, axis2=-1), 0.0))


# ---------------------------------------------------------------------------------------------
# files


def solution_table(rows: Rows, t0_ns: int) -> FloatArray:
    """The numbers of ``solution.csv`` for some rows (with the sigmas when a filter ran)."""
    t = (rows.stamp_ns - t0_ns) * 1e-9
    rpy = np.rad2deg(frames.dcm_to_euler(rows.C_nb))
    cols = [t[:, None], np.rad2deg(rows.lat_rad)[:, None], np.rad2deg(rows.lon_rad)[:, None],
            rows.h_m[:, None], rows.v_n, rpy]
    if rows.filter_cov is not None:
        P = rows.filter_cov
        sd = np.sqrt(np.maximum(np.diagonal(P, axis1=-2, axis2=-1), 0.0))
        cols += [sd[:, 6:9], sd[:, 3:6], np.rad2deg(euler_sigmas(rows.C_nb, P[:, 0:3, 0:3]))]
    return np.concatenate(cols, axis=1) + 0.0  # + 0.0 turns -0.0 into 0.0


class RecordingOutputs:
    """The files of a recording: the tables written as the rows come, the summary at the end.

    ``solution.csv``, ``filter.csv``, ``errors.csv`` and ``summary.json`` (module docstring).

    Parameters
    ----------
    out_dir : Path
    scenario : Scenario
    rec : Recording
    """

    def __init__(self, out_dir: Path, scenario: Scenario, rec: Recording) -> None:
        self.dir = Path(out_dir)
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"--out {self.dir}: cannot create it: {exc.strerror or exc}"
                              ) from None
        self.scenario = scenario
        self.rec = rec
        self.t0_ns = rec.t0_ns
        filt = scenario.nav.filter == "ekf"
        header = ",".join(SOLUTION_COLUMNS + (SIGMA_COLUMNS if filt else ()))
        self.solution = offline.CsvFile(self.dir / SOLUTION_FILE, header)
        self.filter = (offline.FilterCsv(self.dir / offline.FILTER_FILE,
                                         int(scenario.nav.filter_states)) if filt else None)
        self.errors = (offline.ErrorsCsv(self.dir / offline.ERRORS_FILE)
                       if rec.reference is not None else None)

    def rows(self, rows: Rows) -> None:
        """Append a block of rows."""
        data = solution_table(rows, self.t0_ns)
        self.solution.write_lines([",".join(map(repr, r)) for r in data.tolist()])
        if self.filter is not None:
            t = (rows.stamp_ns - self.t0_ns) * 1e-9
            self.filter.write(Rows(rows.key, rows.stamp_ns, t, rows.samples, rows.C_nb,
                                   rows.v_n, rows.lat_rad, rows.lon_rad, rows.h_m, None,
                                   rows.filter_est, rows.filter_cov))

    def error_rows(self, err: NavErrors) -> None:
        """Append errors against the reference."""
        if self.errors is not None:
            self.errors.write(err)

    def close(self, res: RecordingResult, source: dict[str, Any]) -> Path:
        """Close the tables and write ``summary.json``; return its path."""
        for f in (self.solution, self.filter, self.errors):
            if f is not None:
                f.close()
        path = self.dir / offline.SUMMARY_FILE
        summary = recording_summary(self.scenario, self.rec, res, source)
        try:
            path.write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"--out {self.dir}: cannot write {path.name}: "
                              f"{exc.strerror or exc}") from None
        return path


def final_state(core: StreamNavigator) -> Rows | None:
    """The solution after the last integrated sample (an output row or not), one row."""
    nav = core.navigator
    if nav is None or core.counters.integrated == 0:
        return None
    lat, lon, h = nav.position
    key = np.array([core.last_key], dtype=np.int64)
    cov = est = None
    if core.filter is not None:
        cov, est = core.filter.P[None].copy(), core.filter.estimates()[None]
    return Rows(key, key, key * 1e-9, np.array([core.counters.integrated]), nav.C_nb[None],
                np.asarray(nav.v_n, dtype=float)[None], np.array([lat]), np.array([lon]),
                np.array([h]), None, est, cov)


def recording_summary(scenario: Scenario, rec: Recording, res: RecordingResult,
                      source: dict[str, Any]) -> dict[str, Any]:
    """The content of ``summary.json`` of a recording (plain JSON types)."""
    core = res.core
    c = core.counters
    out: dict[str, Any] = {
        "rins_version": rins_nav.__version__,
        "source": source,
        "mode": scenario.nav.mode,
        "time_base": "stamps",
        "t0_stamp_ns": rec.t0_ns,
        "span_s": float((int(rec.imu.t_ns.max()) - rec.t0_ns) * 1e-9),
        "output_rate_hz": float(scenario.nav.output_rate_hz),
        "samples": {"imu": int(rec.imu.t_ns.shape[0]), "integrated": c.integrated,
                    "encoder": c.received["encoder"] if scenario.nav.mode == "rins" else 0,
                    "fixes": 0 if rec.fixes is None else int(rec.fixes.t_ns.shape[0]),
                    "output_rows": res.rows,
                    "missing": dict(c.gaps),
                    "rejected": {k: v for k, v in c.rejected.items() if v}},
        "final": None,
        "warnings": list(res.warnings),
    }
    last = final_state(core)
    if last is not None:
        row = solution_table(last, rec.t0_ns)[0]
        names = SOLUTION_COLUMNS + (SIGMA_COLUMNS if row.shape[0] > len(SOLUTION_COLUMNS)
                                    else ())
        out["final"] = {k: float(v) for k, v in zip(names, row, strict=True)}
    if res.alignment is not None:
        out["alignment"] = res.alignment
    if core.filter is not None and res.final is not None and res.final.filter_est is not None:
        assert res.final.filter_cov is not None
        out["filter"] = filter_summary(res.final.filter_est[0], res.final.filter_cov[0], None,
                                       core.filter.summary)
    if rec.reference is not None:
        fe = res.final_error
        out["errors"] = {
            "reference": rec.reference.topic, "rows": res.error_rows,
            "final": None if fe is None else {
                "t_s": float(fe.t_s[-1]),
                "attitude_error_rad": _finite_list(fe.attitude_rad[-1]),
                "velocity_error_mps": _finite_list(fe.velocity_mps[-1]),
                "position_error_m": _finite_list(fe.position_m[-1])},
            "max_abs": {k: _finite_list(v) for k, v in res.max_abs.items()}}
    out["timing_s"] = {k: float(v) for k, v in res.timing_s.items()}
    out["parameters"] = {s: scenario.values(s) for s in SECTIONS}
    return out


def _finite_list(v: Any) -> list[float | None]:
    """JSON numbers, None for NaN (a quantity the reference does not have)."""
    return [float(x) if math.isfinite(float(x)) else None for x in np.asarray(v).tolist()]
