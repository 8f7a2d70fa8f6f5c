"""From the navigation engineer's frames (NED, FRD) to ROS's (ENU, FLU; REP 103 / REP 105).

rins navigates in the local-level NED frame N with the body frame B = FRD (x forward,
y right, z down). ROS tools expect ENU and FLU (REP 103). This module is the one place where
one becomes the other; the ROS messages (:mod:`rins_sim.ros.std_convert`) only copy numbers.

Frames
------
``N``  local-level NED at the current position (moves with the vehicle).
``B``  body, FRD.
``F``  body, FLU: ``x_b = C_FRD_FLU @ x_f``, the same origin and x-axis as B.
``L``  a local ENU frame fixed to the Earth at an origin (the start position): the
       ``header.frame_id`` of ``nav_msgs/Odometry`` (REP 105's ``odom``: a frame in which the
       dead-reckoned pose drifts continuously, without jumps). Its axes are East, North, Up
       at the origin; a point's position in L is its ECEF offset from the origin rotated
       into those axes (exact, no flat-Earth approximation).
``E``  ECEF (WGS-84).

``C_ENU_NED`` swaps x and y and negates z (``x_enu = C_ENU_NED @ x_ned``); ``C_FRD_FLU`` negates
y and z. Both are symmetric and their own inverse.

Conversions (shapes ``(n, ...)``, stack axis first; a single item also works):

* :func:`odometry_pose`: ``(C_nb, lat, lon, h)`` -> ``(p_l [m], C_lf)``, position of the body
  in L and the DCM taking FLU body coordinates to L (the Odometry quaternion);
* :func:`ned_from_odometry_pose`: the inverse;
* :func:`velocity_flu` / :func:`velocity_ned`: ground velocity (relative to the Earth, hence
  to L) between ``v_n`` (NED) and the body FLU axes (the Odometry ``twist.linear``);
* :func:`angular_rate_flu`: mean angular rate of the body relative to L over an interval,
  in FLU, from two attitudes (the Odometry ``twist.angular``; the navigation state carries no
  rate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.world.earth import WGS84_A_M, WGS84_E2
from rins_sim.world.frames import dcm_to_rotvec

FloatArray = NDArray[np.float64]

C_ENU_NED: FloatArray = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""``x_enu = C_ENU_NED @ x_ned`` (also ``x_ned = C_ENU_NED @ x_enu``)."""
C_FRD_FLU: FloatArray = np.diag([1.0, -1.0, -1.0])
"""``x_frd = C_FRD_FLU @ x_flu`` (also ``x_flu = C_FRD_FLU @ x_frd``)."""

_GEODETIC_ITERATIONS = 10
"""Fixed-point iterations of :func:`geodetic_from_ecef` (each gains a factor ~e^2 = 0.0067;
ten take a start error of 1e-3 rad far below 1e-16 rad)."""


def ecef_from_geodetic(lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike) -> FloatArray:
    """ECEF position [m] of a WGS-84 geodetic position.

    Parameters
    ----------
    lat_rad, lon_rad : array_like, shape (...)
        Geodetic latitude and longitude [rad].
    h_m : array_like, shape (...)
        Ellipsoidal height [m].

    Returns
    -------
    ndarray, shape (..., 3)
    """
    lat = np.asarray(lat_rad, dtype=float)
    lon = np.asarray(lon_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    s = np.sin(lat)
    N = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * s * s)
    rc = (N + h) * np.cos(lat)
    return np.stack([rc * np.cos(lon), rc * np.sin(lon), (N * (1.0 - WGS84_E2) + h) * s],
                    axis=-1)


def geodetic_from_ecef(r_e: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """WGS-84 latitude, longitude [rad] and ellipsoidal height [m] of an ECEF position.

    Fixed-point iteration on the latitude (:data:`_GEODETIC_ITERATIONS`), height from the
    distance to the ellipsoid along the normal (well conditioned at every latitude).

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position [m], away from the Earth's centre.

    Returns
    -------
    lat_rad, lon_rad, h_m : ndarray, shape (...)
    """
    r = np.asarray(r_e, dtype=float)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(_GEODETIC_ITERATIONS):
        s = np.sin(lat)
        N = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * s * s)
        lat = np.arctan2(z + WGS84_E2 * N * s, p)
    s, c = np.sin(lat), np.cos(lat)
    h = p * c + z * s - WGS84_A_M * np.sqrt(1.0 - WGS84_E2 * s * s)
    return lat, lon, h


def C_ne(lat_rad: ArrayLike, lon_rad: ArrayLike) -> FloatArray:
    """DCM taking ECEF coordinates to local NED at a position: ``x_n = C_ne @ x_e``.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    lat = np.asarray(lat_rad, dtype=float)
    lon = np.asarray(lon_rad, dtype=float)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    z = np.zeros_like(sl)
    return np.stack([np.stack([-sl * co, -sl * so, cl], axis=-1),
                     np.stack([-so, co, z], axis=-1),
                     np.stack([-cl * co, -cl * so, -sl], axis=-1)], axis=-2)


@dataclass(frozen=True)
class LocalEnu:
    """The fixed local ENU frame L of the Odometry pose, at an origin (module docstring).

    Attributes
    ----------
    lat0_rad, lon0_rad, h0_m : float
        Origin (the start position), WGS-84.
    """

    lat0_rad: float
    lon0_rad: float
    h0_m: float

    @property
    def r0_e(self) -> FloatArray:
        """ECEF position of the origin [m], shape (3,)."""
        return ecef_from_geodetic(self.lat0_rad, self.lon0_rad, self.h0_m)

    @property
    def C_le(self) -> FloatArray:
        """DCM taking ECEF coordinates to L, shape (3, 3)."""
        return C_ENU_NED @ C_ne(self.lat0_rad, self.lon0_rad)

    def odometry_pose(self, C_nb: ArrayLike, lat_rad: ArrayLike, lon_rad: ArrayLike,
                      h_m: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Pose in L of a navigation state.

        Parameters
        ----------
        C_nb : array_like, shape (..., 3, 3)
            Body (FRD) to local NED at the position.
        lat_rad, lon_rad, h_m : array_like, shape (...)
            Position (WGS-84).

        Returns
        -------
        p_l : ndarray, shape (..., 3)
            Position of the body origin in L [m] (East, North, Up at the origin).
        C_lf : ndarray, shape (..., 3, 3)
            DCM taking body FLU coordinates to L (``C_le C_en C_nb C_FRD_FLU``).
        """
        C_le = self.C_le
        p_l = (ecef_from_geodetic(lat_rad, lon_rad, h_m) - self.r0_e) @ C_le.T
        C_en = np.swapaxes(C_ne(lat_rad, lon_rad), -1, -2)
        C_lf = C_le @ C_en @ np.asarray(C_nb, dtype=float) @ C_FRD_FLU
        return p_l, C_lf

    def ned_from_odometry_pose(self, p_l: ArrayLike, C_lf: ArrayLike
                               ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Inverse of :meth:`odometry_pose`.

        Returns
        -------
        C_nb : ndarray, shape (..., 3, 3)
        lat_rad, lon_rad, h_m : ndarray, shape (...)
        """
        C_le = self.C_le
        r_e = np.asarray(p_l, dtype=float) @ C_le + self.r0_e
        lat, lon, h = geodetic_from_ecef(r_e)
        C_nb = C_ne(lat, lon) @ C_le.T @ np.asarray(C_lf, dtype=float) @ C_FRD_FLU
        return C_nb, lat, lon, h


def velocity_flu(C_nb: ArrayLike, v_n: ArrayLike) -> FloatArray:
    """Ground velocity in body FLU axes [m/s]: ``C_FRD_FLU C_nb^T v_n``.

    Parameters
    ----------
    C_nb : array_like, shape (..., 3, 3)
    v_n : array_like, shape (..., 3)
        Velocity relative to the Earth, NED [m/s].

    Returns
    -------
    ndarray, shape (..., 3)
    """
    C = np.asarray(C_nb, dtype=float)
    v_b = np.einsum("...ji,...j->...i", C, np.asarray(v_n, dtype=float))
    return v_b @ C_FRD_FLU


def velocity_ned(C_nb: ArrayLike, v_f: ArrayLike) -> FloatArray:
    """Inverse of :func:`velocity_flu`: ``v_n = C_nb C_FRD_FLU v_f`` [m/s], shape (..., 3)."""
    v_b = np.asarray(v_f, dtype=float) @ C_FRD_FLU
    return np.einsum("...ij,...j->...i", np.asarray(C_nb, dtype=float), v_b)


def angular_rate_flu(C_lf_prev: ArrayLike, C_lf: ArrayLike, dt_s: ArrayLike) -> FloatArray:
    """Mean angular rate of the body relative to L over ``dt_s``, in body FLU [rad/s].

    ``rotvec(C_lf_prev^T C_lf) / dt``: exact for a constant rate (constant axis in the body),
    the mean rate otherwise.

    Parameters
    ----------
    C_lf_prev, C_lf : array_like, shape (..., 3, 3)
        Attitudes (FLU to L) at the start and end of each interval.
    dt_s : array_like, shape (...)
        Intervals [s], > 0.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    dC = np.swapaxes(np.asarray(C_lf_prev, dtype=float), -1, -2) @ np.asarray(C_lf, dtype=float)
    return dcm_to_rotvec(dC) / np.asarray(dt_s, dtype=float)[..., None]


def std_covariances(P_nav: ArrayLike, C_nb: ArrayLike
                    ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ROS covariance fields of a navigation filter's 9 x 9 error covariance.

    Parameters
    ----------
    P_nav : array_like, shape (9, 9)
        Covariance of the attitude (about N, E, D) [rad], velocity (NED) [m/s] and position
        (NED) [m] errors.
    C_nb : array_like, shape (3, 3)
        Body (FRD) to NED.

    Returns
    -------
    pose : ndarray, shape (36,)
        ``Odometry.pose.covariance``: position then rotation about the L axes (ENU; the
        local frame at the position, a good approximation of L near its origin), row-major.
    twist : ndarray, shape (36,)
        ``Odometry.twist.covariance``: linear velocity in body FLU; the angular-rate block
        is not estimated (zeros).
    fix : ndarray, shape (9,)
        ``NavSatFix.position_covariance``: east, north, up [m^2], row-major.
    """
    P = np.asarray(P_nav, dtype=float).reshape(9, 9)
    t = C_ENU_NED
    att, vel, pos = slice(0, 3), slice(3, 6), slice(6, 9)
    pose = np.zeros((6, 6))
    pose[:3, :3] = t @ P[pos, pos] @ t.T
    pose[3:, 3:] = t @ P[att, att] @ t.T
    pose[:3, 3:] = t @ P[pos, att] @ t.T
    pose[3:, :3] = pose[:3, 3:].T
    c_fn = C_FRD_FLU.T @ np.asarray(C_nb, dtype=float).T  # NED -> FLU
    twist = np.zeros((6, 6))
    twist[:3, :3] = c_fn @ P[vel, vel] @ c_fn.T
    return pose.ravel(), twist.ravel(), pose[:3, :3].ravel().copy()
