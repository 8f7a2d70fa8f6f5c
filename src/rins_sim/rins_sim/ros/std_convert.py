"""Standard ROS messages of rins data: Odometry, NavSatFix, JointState.

Pure functions (no node, no DDS). The frame math (NED/FRD to ENU/FLU) is in
:mod:`rins_sim.world.enu`; here numbers are only copied into fields and back.

``nav_msgs/Odometry`` (REP 103 / REP 105)
    ``header.frame_id``: the fixed local ENU frame L at the start position
    (``nav.odom_frame_id``, default ``odom``); ``child_frame_id``: the body in FLU
    (``shared.body_frame_id``, the root link of the URDF, :mod:`rins_sim.world.urdf`);
    ``pose.pose``: body position in L [m] and the quaternion of ``C_lf`` (FLU to L);
    ``twist.twist``: ground velocity [m/s] and angular rate relative to L [rad/s], both in
    body FLU axes. Covariances are zero: the strapdown navigation does not estimate them.
``sensor_msgs/NavSatFix``
    WGS-84 latitude and longitude [deg], ellipsoidal height [m] (``altitude``),
    ``status.status = STATUS_FIX`` (a position is available; no GNSS service,
    ``status.service = 0``), ``position_covariance_type = COVARIANCE_TYPE_UNKNOWN``;
    ``header.frame_id``: ``nav.fix_frame_id`` (default: the body frame).
``sensor_msgs/JointState``
    One joint per table axis (:func:`rins_sim.world.urdf.joint_names`), position = encoder
    angle [rad], velocity = encoder rate [rad/s], no effort; the encoder reading's stamp.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Point, Quaternion, Vector3
from nav_msgs.msg import Odometry
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import JointState, NavSatFix, NavSatStatus

from rins_sim.ros.convert import FixedCdr, from_time, stamp_values, to_time
from rins_sim.world import frames
from rins_sim.world.enu import LocalEnu, velocity_ned

FloatArray = NDArray[np.float64]


def _vec(v: ArrayLike) -> Vector3:
    x = np.asarray(v, dtype=float)
    return Vector3(x=float(x[0]), y=float(x[1]), z=float(x[2]))


def _arr(v: Any) -> FloatArray:
    return np.array([v.x, v.y, v.z], dtype=float)


def odometry_msg(stamp_ns: int, frame_id: str, child_frame_id: str, p_l: ArrayLike,
                 C_lf: ArrayLike, v_f: ArrayLike, omega_f: ArrayLike,
                 pose_cov: ArrayLike | None = None,
                 twist_cov: ArrayLike | None = None) -> Odometry:
    """An ``Odometry`` (module docstring).

    Parameters
    ----------
    stamp_ns : int
    frame_id, child_frame_id : str
        The fixed ENU frame L and the FLU body frame.
    p_l : array_like, shape (3,)
        Body position in L [m].
    C_lf : array_like, shape (3, 3)
        FLU body to L.
    v_f, omega_f : array_like, shape (3,)
        Ground velocity [m/s] and angular rate relative to L [rad/s], FLU axes.
    pose_cov, twist_cov : array_like, shape (36,), optional
        Covariances (a navigation filter's, :func:`rins_sim.world.enu.std_covariances`);
        zeros (unknown) without.
    """
    m = Odometry()
    m.header.stamp = to_time(stamp_ns)
    m.header.frame_id = frame_id
    m.child_frame_id = child_frame_id
    p = np.asarray(p_l, dtype=float)
    m.pose.pose.position = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
    w, x, y, z = (float(c) for c in frames.dcm_to_quat(np.asarray(C_lf, dtype=float)))
    m.pose.pose.orientation = Quaternion(x=x, y=y, z=z, w=w)
    m.twist.twist.linear = _vec(v_f)
    m.twist.twist.angular = _vec(omega_f)
    if pose_cov is not None:
        m.pose.covariance = [float(x) for x in np.asarray(pose_cov, dtype=float).ravel()]
    if twist_cov is not None:
        m.twist.covariance = [float(x) for x in np.asarray(twist_cov, dtype=float).ravel()]
    return m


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


def navsatfix_msg(stamp_ns: int, frame_id: str, lat_rad: float, lon_rad: float,
                  h_m: float, cov_enu: ArrayLike | None = None) -> NavSatFix:
    """A ``NavSatFix`` of a WGS-84 position (module docstring).

    ``cov_enu`` (shape (9,), east/north/up [m^2]) sets ``position_covariance`` with type
    KNOWN; without it the type is UNKNOWN.
    """
    m = NavSatFix()
    m.header.stamp = to_time(stamp_ns)
    m.header.frame_id = frame_id
    m.status = NavSatStatus(status=NavSatStatus.STATUS_FIX, service=0)
    m.latitude = math.degrees(float(lat_rad))
    m.longitude = math.degrees(float(lon_rad))
    m.altitude = float(h_m)
    m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
    if cov_enu is not None:
        m.position_covariance = [float(x) for x in np.asarray(cov_enu, dtype=float).ravel()]
        m.position_covariance_type = NavSatFix.COVARIANCE_TYPE_KNOWN
    return m


def navsatfix_values(msg: NavSatFix) -> tuple[int, float, float, float]:
    """``(stamp_ns, lat_rad, lon_rad, h_m)`` of a ``NavSatFix``."""
    return (from_time(msg.header.stamp), math.radians(msg.latitude),
            math.radians(msg.longitude), msg.altitude)


def joint_state_codec(names: Sequence[str]) -> FixedCdr:
    """:class:`FixedCdr` of the table's ``JointState`` stream.

    Values (:func:`joint_state_values`): sec, nanosec, the positions, then the velocities,
    outer to inner.
    """
    n = len(names)
    msg = JointState(name=list(names), position=[0.0] * n, velocity=[0.0] * n)
    fields = [("header.stamp.sec", "i"), ("header.stamp.nanosec", "I")]
    fields += [(f"position[{i}]", "d") for i in range(n)]
    fields += [(f"velocity[{i}]", "d") for i in range(n)]
    return FixedCdr(msg, fields)


def joint_state_values(stamp_ns: int, angles_rad: Sequence[float],
                       rates_rps: Sequence[float]) -> list[Any]:
    """:func:`joint_state_codec` values of one encoder reading."""
    return [*stamp_values(stamp_ns), *angles_rad, *rates_rps]
