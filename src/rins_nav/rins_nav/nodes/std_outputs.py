"""The navigation solution in standard messages: ``nav/odometry`` and ``nav/fix``.

Beside ``nav/state`` (``rins_msgs/NavState``, NED/FRD), a navigation node publishes, with the
same stamps:

* ``nav/odometry`` (``nav_msgs/Odometry``, REP 103 / REP 105): pose in the local ENU frame
  fixed at the start position (``nav.odom_frame_id``), child frame the body in FLU
  (``shared.body_frame_id``, the URDF's root), twist in the body frame (FLU): the ground
  velocity, and the mean angular rate relative to the ENU frame since the previous output
  (zero for the first);
* ``nav/fix`` (``sensor_msgs/NavSatFix``): WGS-84 latitude, longitude [deg] and ellipsoidal
  height [m], covariance type unknown.

:class:`StdMessages` builds the messages (no node), :class:`StdOutputs` publishes them. Frame
math: :mod:`rins_sim.world.enu`; fields: :mod:`rins_sim.ros.std_convert`. QoS: the
navigation outputs' (:func:`rins_sim.ros.node.output_qos`: reliable, transient local, the
last ``nav.output_history`` rows).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import ArrayLike
from sensor_msgs.msg import NavSatFix

from rins_sim.ros import node as ros_node
from rins_sim.ros import std_convert
from rins_sim.world import enu, frames
from rins_sim.world.grid import NS_PER_S

ODOMETRY_TOPIC = "nav/odometry"
FIX_TOPIC = "nav/fix"


class StdMessages:
    """The ``Odometry`` and ``NavSatFix`` of successive navigation states (no node, no DDS).

    Parameters
    ----------
    lat0_rad, lon0_rad, h0_m : float
        Start position: the origin of the ENU frame of the Odometry pose.
    odom_frame_id : str
        ``nav.odom_frame_id``.
    body_frame_id : str
        ``shared.body_frame_id``: Odometry ``child_frame_id`` (body, FLU).
    fix_frame_id : str
        ``nav.fix_frame_id``; empty: ``body_frame_id``.
    """

    def __init__(self, lat0_rad: float, lon0_rad: float, h0_m: float, odom_frame_id: str,
                 body_frame_id: str, fix_frame_id: str = "") -> None:
        self.local = enu.LocalEnu(float(lat0_rad), float(lon0_rad), float(h0_m))
        self.odom_frame_id = odom_frame_id
        self.body_frame_id = body_frame_id
        self.fix_frame_id = fix_frame_id or body_frame_id
        self._odom = std_convert.odometry_codec(odom_frame_id, body_frame_id)
        self._fix = std_convert.navsatfix_codec(self.fix_frame_id)
        self._prev: tuple[int, np.ndarray] | None = None

    @classmethod
    def from_scenario(cls, scenario: Any) -> StdMessages:
        """Origin at the scenario's start position, its frame ids."""
        w, nav = scenario.world, scenario.nav
        return cls(np.deg2rad(w.latitude_deg), np.deg2rad(w.longitude_deg), w.height_m,
                   nav.odom_frame_id, w.body_frame_id, nav.fix_frame_id)

    def encode(self, stamps_ns: Sequence[int], C_nb: ArrayLike, v_n: ArrayLike,
               lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike,
               P_nav: ArrayLike | None = None) -> tuple[list[bytes], list[bytes]]:
        """Serialized ``Odometry`` and ``NavSatFix`` of successive states (frame math at once).

        Updates the angular-rate memory (the twist's rate is the mean since the previous
        state, zero for the first).

        Parameters
        ----------
        stamps_ns : sequence of int, shape (m,)
            The states' stamps (``nav/state``'s), ascending.
        C_nb : array_like, shape (m, 3, 3)
            Body (FRD) to NED.
        v_n : array_like, shape (m, 3)
            Velocity, NED [m/s].
        lat_rad, lon_rad, h_m : array_like, shape (m,)
            Position, WGS-84.
        P_nav : array_like, shape (m, 9, 9), optional
            The filter's covariance of the attitude, velocity and position errors: the
            messages' covariance fields (:func:`rins_sim.world.enu.std_covariances`).

        Returns
        -------
        odometry, fix : list of bytes, length m
        """
        C = np.asarray(C_nb, dtype=float).reshape(-1, 3, 3)
        m = C.shape[0]
        if m == 0:
            return [], []
        stamps = [int(x) for x in stamps_ns]
        lat = np.asarray(lat_rad, dtype=float).reshape(m)
        lon = np.asarray(lon_rad, dtype=float).reshape(m)
        h = np.asarray(h_m, dtype=float).reshape(m)
        p_l, C_lf = self.local.odometry_pose(C, lat, lon, h)
        v_f = enu.velocity_flu(C, np.asarray(v_n, dtype=float).reshape(m, 3))
        q_lf = frames.dcm_to_quat(C_lf)
        # mean rate since the previous state: that of the last call for the first row
        prev_C = np.concatenate([C_lf[:1] if self._prev is None else self._prev[1][None],
                                 C_lf[:-1]])
        prev_t = np.array([stamps[0] if self._prev is None else self._prev[0], *stamps[:-1]])
        dt_s = (np.array(stamps) - prev_t) / NS_PER_S
        omega_f = enu.angular_rate_flu(prev_C, C_lf, np.where(dt_s > 0.0, dt_s, 1.0))
        omega_f[dt_s <= 0.0] = 0.0
        self._prev = (stamps[-1], C_lf[-1])
        cov: list[tuple[Any, Any, Any]] = [(None, None, None)] * m
        if P_nav is not None:
            P = np.asarray(P_nav, dtype=float).reshape(m, 9, 9)
            cov = [tuple(c.tolist() for c in enu.std_covariances(P[i], C[i]))
                   for i in range(m)]
        p, q, v, w = p_l.tolist(), q_lf.tolist(), v_f.tolist(), omega_f.tolist()
        la, lo, hh = lat.tolist(), lon.tolist(), h.tolist()
        odom = [self._odom.encode(std_convert.odometry_fields(
            stamps[i], p[i], q[i], v[i], w[i], cov[i][0], cov[i][1])) for i in range(m)]
        fix = [self._fix.encode(std_convert.navsatfix_fields(stamps[i], la[i], lo[i], hh[i],
                                                            cov[i][2])) for i in range(m)]
        return odom, fix

    def messages(self, stamp_ns: int, C_nb: ArrayLike, v_n: ArrayLike, lat_rad: float,
                 lon_rad: float, h_m: float, P_nav: ArrayLike | None = None
                 ) -> tuple[Odometry, NavSatFix]:
        """The two message objects of one navigation state (:meth:`encode` of one row).

        Parameters
        ----------
        stamp_ns : int
            The state's stamp (``nav/state``'s).
        C_nb : array_like, shape (3, 3)
            Body (FRD) to NED.
        v_n : array_like, shape (3,)
            Velocity, NED [m/s].
        lat_rad, lon_rad, h_m : float
            Position, WGS-84.
        P_nav : array_like, shape (9, 9), optional
            The filter's covariance of the attitude, velocity and position errors.
        """
        odom, fix = self.encode([stamp_ns], np.asarray(C_nb, dtype=float)[None],
                                np.asarray(v_n, dtype=float)[None], [lat_rad], [lon_rad],
                                [h_m], None if P_nav is None
                                else np.asarray(P_nav, dtype=float)[None])
        return self._odom.deserialize(odom[0]), self._fix.deserialize(fix[0])


class StdOutputs:
    """Publishers of ``nav/odometry`` and ``nav/fix`` for a navigation node.

    Parameters
    ----------
    node : rclpy.node.Node
        The navigation node (topics are relative to its namespace).
    messages : StdMessages
        What to publish (origin, frame ids).
    qos : rclpy.qos.QoSProfile, optional
        The navigation outputs' (default :func:`rins_sim.ros.node.output_qos`).
    """

    def __init__(self, node: Any, messages: StdMessages, qos: Any = None) -> None:
        self.std = messages
        qos = ros_node.output_qos() if qos is None else qos
        self.pub_odometry = node.create_publisher(Odometry, ODOMETRY_TOPIC, qos)
        self.pub_fix = node.create_publisher(NavSatFix, FIX_TOPIC, qos)
        self.published = 0

    @classmethod
    def from_scenario(cls, node: Any, scenario: Any) -> StdOutputs:
        """The outputs of a scenario (:meth:`StdMessages.from_scenario`)."""
        return cls(node, StdMessages.from_scenario(scenario))

    def publish(self, stamps_ns: Sequence[int], C_nb: ArrayLike, v_n: ArrayLike,
                lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike,
                P_nav: ArrayLike | None = None) -> None:
        """Publish ``nav/odometry`` and ``nav/fix`` of successive states.

        Arguments as :meth:`StdMessages.encode` (shapes (m, ...)).
        """
        odom, fix = self.std.encode(stamps_ns, C_nb, v_n, lat_rad, lon_rad, h_m, P_nav)
        for a, b in zip(odom, fix, strict=True):
            self.pub_odometry.publish(a)
            self.pub_fix.publish(b)
        self.published += len(odom)

    @property
    def publishers(self) -> tuple[Any, Any]:
        """The two publishers (for subscription counts and acknowledgements)."""
        return self.pub_odometry, self.pub_fix
