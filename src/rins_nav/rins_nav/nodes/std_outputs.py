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
navigation outputs' (:func:`rins_sim.ros.node.output_qos`: reliable, keep-all, transient
local).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from nav_msgs.msg import Odometry
from numpy.typing import ArrayLike
from sensor_msgs.msg import NavSatFix

from rins_sim.ros import node as ros_node
from rins_sim.ros import std_convert
from rins_sim.world import enu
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
        self._prev: tuple[int, np.ndarray] | None = None

    @classmethod
    def from_scenario(cls, scenario: Any) -> StdMessages:
        """Origin at the scenario's start position, its frame ids."""
        w, nav = scenario.world, scenario.nav
        return cls(np.deg2rad(w.latitude_deg), np.deg2rad(w.longitude_deg), w.height_m,
                   nav.odom_frame_id, w.body_frame_id, nav.fix_frame_id)

    def messages(self, stamp_ns: int, C_nb: ArrayLike, v_n: ArrayLike, lat_rad: float,
                 lon_rad: float, h_m: float, P_nav: ArrayLike | None = None
                 ) -> tuple[Odometry, NavSatFix]:
        """The two messages of one navigation state (updates the angular-rate memory).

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
            The filter's covariance of the attitude, velocity and position errors: the
            messages' covariance fields (:func:`rins_sim.world.enu.std_covariances`).
        """
        C = np.asarray(C_nb, dtype=float)
        p_l, C_lf = self.local.odometry_pose(C, lat_rad, lon_rad, h_m)
        v_f = enu.velocity_flu(C, v_n)
        omega_f = np.zeros(3)
        if self._prev is not None and stamp_ns > self._prev[0]:
            omega_f = enu.angular_rate_flu(self._prev[1], C_lf,
                                           (stamp_ns - self._prev[0]) / NS_PER_S)
        self._prev = (int(stamp_ns), C_lf)
        pose_cov = twist_cov = fix_cov = None
        if P_nav is not None:
            pose_cov, twist_cov, fix_cov = enu.std_covariances(P_nav, C)
        odom = std_convert.odometry_msg(stamp_ns, self.odom_frame_id, self.body_frame_id, p_l,
                                        C_lf, v_f, omega_f, pose_cov, twist_cov)
        fix = std_convert.navsatfix_msg(stamp_ns, self.fix_frame_id, lat_rad, lon_rad, h_m,
                                        fix_cov)
        return odom, fix


class StdOutputs:
    """Publishers of ``nav/odometry`` and ``nav/fix`` for a navigation node.

    Parameters
    ----------
    node : rclpy.node.Node
        The navigation node (topics are relative to its namespace).
    messages : StdMessages
        What to publish (origin, frame ids).
    """

    def __init__(self, node: Any, messages: StdMessages) -> None:
        self.std = messages
        qos = ros_node.output_qos()
        self.pub_odometry = node.create_publisher(Odometry, ODOMETRY_TOPIC, qos)
        self.pub_fix = node.create_publisher(NavSatFix, FIX_TOPIC, qos)
        self.published = 0

    @classmethod
    def from_scenario(cls, node: Any, scenario: Any) -> StdOutputs:
        """The outputs of a scenario (:meth:`StdMessages.from_scenario`)."""
        return cls(node, StdMessages.from_scenario(scenario))

    def publish(self, stamp_ns: int, C_nb: ArrayLike, v_n: ArrayLike, lat_rad: float,
                lon_rad: float, h_m: float, P_nav: ArrayLike | None = None) -> None:
        """Publish ``nav/odometry`` and ``nav/fix`` of one state (:meth:`StdMessages.messages`)."""
        odom, fix = self.std.messages(stamp_ns, C_nb, v_n, lat_rad, lon_rad, h_m, P_nav)
        self.pub_odometry.publish(odom)
        self.pub_fix.publish(fix)
        self.published += 1

    @property
    def publishers(self) -> tuple[Any, Any]:
        """The two publishers (for subscription counts and acknowledgements)."""
        return self.pub_odometry, self.pub_fix
