"""Standard ROS messages of rins data: Odometry, NavSatFix, JointState.

Pure functions (no node, no DDS). The frame math (NED/FRD to ENU/FLU) is in
:mod:`rins_sim.world.enu`; here numbers are only copied into fields and back. Each stream
is written through a fixed-layout codec (:class:`rins_sim.ros.convert.FixedCdr`: the field
values are packed into a serialized template).

``nav_msgs/Odometry`` (REP 103 / REP 105)
    ``header.frame_id``: the fixed local ENU frame L at the start position
    (``nav.odom_frame_id``, default ``odom``); ``child_frame_id``: the body in FLU
    (``shared.body_frame_id``, the root link of the URDF, :mod:`rins_sim.world.urdf`);
    ``pose.pose``: body position in L [m] and the quaternion of ``C_lf`` (FLU to L);
    ``twist.twist``: ground velocity [m/s] and angular rate relative to L [rad/s], both in
    body FLU axes. Covariances are zero unless a navigation filter estimates them.
``sensor_msgs/NavSatFix``
    WGS-84 latitude and longitude [deg], ellipsoidal height [m] (``altitude``),
    ``status.status = STATUS_FIX`` (a position is available; no GNSS service,
    ``status.service = 0``), ``position_covariance_type = COVARIANCE_TYPE_UNKNOWN``;
    ``header.frame_id``: ``nav.fix_frame_id`` (default: the body frame).
``sensor_msgs/JointState``
    One joint per table axis (:func:`rins_sim.world.urdf.joint_names`), position = encoder
    angle [rad], velocity = encoder rate [rad/s], effort NaN per joint (no torque is
    measured: what ros2_control's joint_state_broadcaster publishes for an absent
    interface); the encoder reading's stamp. An empty ``effort`` would end the message with
    a sequence length that rclpy writes without the padding rosbags' reader expects, so
    ``rosbags.highlevel.AnyReader`` could not read the topic.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import NDArray
from sensor_msgs.msg import JointState, NavSatFix, NavSatStatus
from std_msgs.msg import Header

from rins_sim.ros.convert import FixedCdr, from_time, stamp_values
from rins_sim.world import frames
from rins_sim.world.enu import LocalEnu, velocity_ned

FloatArray = NDArray[np.float64]


def _arr(v: Any) -> FloatArray:
    return np.array([v.x, v.y, v.z], dtype=float)


_XYZ = ("x", "y", "z")
_ODOMETRY_FIELDS: tuple[tuple[str, str], ...] = (
    ("header.stamp.sec", "i"), ("header.stamp.nanosec", "I"),
    *((f"pose.pose.position.{c}", "d") for c in _XYZ),
    *((f"pose.pose.orientation.{c}", "d") for c in (*_XYZ, "w")),
    *((f"pose.covariance[{i}]", "d") for i in range(36)),
    *((f"twist.twist.linear.{c}", "d") for c in _XYZ),
    *((f"twist.twist.angular.{c}", "d") for c in _XYZ),
    *((f"twist.covariance[{i}]", "d") for i in range(36)),
)
_FIX_FIELDS: tuple[tuple[str, str], ...] = (
    ("header.stamp.sec", "i"), ("header.stamp.nanosec", "I"),
    ("latitude", "d"), ("longitude", "d"), ("altitude", "d"),
    *((f"position_covariance[{i}]", "d") for i in range(9)),
    ("position_covariance_type", "B"),
)
_ZEROS_36 = (0.0,) * 36


@functools.lru_cache(maxsize=16)
def odometry_codec(frame_id: str, child_frame_id: str) -> FixedCdr:
    """:class:`FixedCdr` of an ``Odometry`` stream (values: :func:`odometry_fields`)."""
    return FixedCdr(Odometry(header=Header(frame_id=frame_id), child_frame_id=child_frame_id),
                    _ODOMETRY_FIELDS)


@functools.lru_cache(maxsize=16)
def navsatfix_codec(frame_id: str) -> FixedCdr:
    """:class:`FixedCdr` of a ``NavSatFix`` stream (values: :func:`navsatfix_fields`)."""
    status = NavSatStatus(status=NavSatStatus.STATUS_FIX, service=0)
    return FixedCdr(NavSatFix(header=Header(frame_id=frame_id), status=status), _FIX_FIELDS)


def odometry_fields(stamp_ns: int, p_l: Sequence[float], q_lf: Sequence[float],
                    v_f: Sequence[float], omega_f: Sequence[float],
                    pose_cov: Sequence[float] | None = None,
                    twist_cov: Sequence[float] | None = None) -> list[Any]:
    """:func:`odometry_codec` values of one state (module docstring).

    Parameters
    ----------
    stamp_ns : int
    p_l : sequence of float, shape (3,)
        Body position in the ENU frame L [m].
    q_lf : sequence of float, shape (4,)
        Quaternion ``(w, x, y, z)`` of ``C_lf`` (FLU body to L).
    v_f, omega_f : sequence of float, shape (3,)
        Ground velocity [m/s] and angular rate relative to L [rad/s], FLU axes.
    pose_cov, twist_cov : sequence of float, shape (36,), optional
        Covariances (a navigation filter's, :func:`rins_sim.world.enu.std_covariances`);
        zeros (unknown) without.
    """
    w, x, y, z = q_lf
    return [*stamp_values(stamp_ns), *p_l, x, y, z, w,
            *(_ZEROS_36 if pose_cov is None else pose_cov), *v_f, *omega_f,
            *(_ZEROS_36 if twist_cov is None else twist_cov)]


def navsatfix_fields(stamp_ns: int, lat_rad: float, lon_rad: float, h_m: float,
                     cov_enu: Sequence[float] | None = None) -> list[Any]:
    """:func:`navsatfix_codec` values of a WGS-84 position (module docstring).

    ``cov_enu`` (shape (9,), east/north/up [m^2]) sets ``position_covariance`` with type
    KNOWN; without it the type is UNKNOWN.
    """
    if cov_enu is None:
        cov, kind = (0.0,) * 9, NavSatFix.COVARIANCE_TYPE_UNKNOWN
    else:
        cov, kind = cov_enu, NavSatFix.COVARIANCE_TYPE_KNOWN
    return [*stamp_values(stamp_ns), math.degrees(float(lat_rad)),
            math.degrees(float(lon_rad)), float(h_m), *cov, kind]


def odometry_values(msg: Odometry) -> tuple[int, FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(stamp_ns, p_l (3,), C_lf (3, 3), v_f (3,), omega_f (3,))`` of an ``Odometry``."""
    o = msg.pose.pose.orientation
    C = frames.quat_to_dcm(np.array([o.w, o.x, o.y, o.z]))
    return (from_time(msg.header.stamp), _arr(msg.pose.pose.position), C,
            _arr(msg.twist.twist.linear), _arr(msg.twist.twist.angular))


def ned_from_odometry(msg: Odometry, local: LocalEnu
                      ) -> tuple[int, FloatArray, FloatArray, float, float, float]:
    """The navigation state (NED/FRD) of an ``Odometry``: the inverse of the publisher's way.

    Returns
    -------
    tuple
        ``(stamp_ns, C_nb (3, 3), v_n (3,), lat_rad, lon_rad, h_m)``, the shape of
        :func:`rins_sim.ros.convert.nav_state_from_msg`.
    """
    stamp, p_l, C_lf, v_f, _ = odometry_values(msg)
    C_nb, lat, lon, h = local.ned_from_odometry_pose(p_l, C_lf)
    return stamp, C_nb, velocity_ned(C_nb, v_f), float(lat), float(lon), float(h)


def navsatfix_values(msg: NavSatFix) -> tuple[int, float, float, float]:
    """``(stamp_ns, lat_rad, lon_rad, h_m)`` of a ``NavSatFix``."""
    return (from_time(msg.header.stamp), math.radians(msg.latitude),
            math.radians(msg.longitude), msg.altitude)


def joint_state_codec(names: Sequence[str]) -> FixedCdr:
    """:class:`FixedCdr` of the table's ``JointState`` stream.

    Values (:func:`joint_state_values`): sec, nanosec, the positions, then the velocities,
    outer to inner; the efforts are NaN (constant, in the template).
    """
    n = len(names)
    msg = JointState(name=list(names), position=[0.0] * n, velocity=[0.0] * n,
                     effort=[math.nan] * n)
    fields = [("header.stamp.sec", "i"), ("header.stamp.nanosec", "I")]
    fields += [(f"position[{i}]", "d") for i in range(n)]
    fields += [(f"velocity[{i}]", "d") for i in range(n)]
    return FixedCdr(msg, fields)


def joint_state_values(stamp_ns: int, angles_rad: Sequence[float],
                       rates_rps: Sequence[float]) -> list[Any]:
    """:func:`joint_state_codec` values of one encoder reading."""
    return [*stamp_values(stamp_ns), *angles_rad, *rates_rps]
