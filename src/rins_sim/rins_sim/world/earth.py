"""WGS-84 Earth: constants, radii of curvature, normal gravity, Earth and transport rates.

All angles in radians, lengths in metres, rates in rad/s; vectors in the local-level NED
frame N. The :class:`EarthModel` switch ``rotation`` removes Earth rotation from the whole
world (truth and navigation alike), as the paper's simulations do; gravity then keeps its
normal (Somigliana) value so that the only change is the missing rate.

References: NIMA TR8350.2 (WGS-84), Groves, *Principles of GNSS, Inertial, and Multisensor
Integrated Navigation Systems*, 2nd ed., ch. 2 (radii, gravity, transport rate).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

WGS84_A_M = 6378137.0
"""Semi-major axis [m]."""
WGS84_F = 1.0 / 298.257223563
"""Flattening [-]."""
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""First eccentricity squared [-]."""
WGS84_B_M = WGS84_A_M * (1.0 - WGS84_F)
"""Semi-minor axis [m]."""
WGS84_OMEGA_IE_RPS = 7.292115e-5
"""Earth rotation rate relative to inertial space [rad/s]."""
WGS84_GM_M3PS2 = 3.986004418e14
"""Earth's gravitational constant [m^3/s^2]."""
GAMMA_EQUATOR_MPS2 = 9.7803253359
"""Normal gravity on the equator [m/s^2]."""
GAMMA_POLE_MPS2 = 9.8321849378
"""Normal gravity at the poles [m/s^2]."""
_SOMIGLIANA_K = (WGS84_B_M * GAMMA_POLE_MPS2) / (WGS84_A_M * GAMMA_EQUATOR_MPS2) - 1.0


@dataclass(frozen=True)
class EarthModel:
    """Which Earth the world and the navigation share.

    Attributes
    ----------
    rotation : bool
        Earth rotates at :data:`WGS84_OMEGA_IE_RPS` when True; not at all when False.
    """

    rotation: bool = True

    @property
    def omega_ie_rps(self) -> float:
        """Earth rate magnitude [rad/s] in this model (0 when rotation is off)."""
        return WGS84_OMEGA_IE_RPS if self.rotation else 0.0


def radii(lat_rad: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Meridian and transverse radii of curvature.

    Parameters
    ----------
    lat_rad : array_like, shape (...)
        Geodetic latitude [rad].

    Returns
    -------
    R_n_m, R_e_m : ndarray, shape (...)
        North-south (meridian) and east-west (prime vertical) radii [m].
    """
    s2 = np.sin(np.asarray(lat_rad, dtype=float)) ** 2
    den = 1.0 - WGS84_E2 * s2
    R_e = WGS84_A_M / np.sqrt(den)
    R_n = WGS84_A_M * (1.0 - WGS84_E2) / den**1.5
    return R_n, R_e


def radii_lat_derivatives(lat_rad: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Derivatives of the meridian and transverse radii with respect to latitude.

    Parameters
    ----------
    lat_rad : array_like, shape (...)
        Geodetic latitude [rad].

    Returns
    -------
    dR_n_m, dR_e_m : ndarray, shape (...)
        ``dR_n/dlat`` and ``dR_e/dlat`` of :func:`radii` [m/rad].
    """
    lat = np.asarray(lat_rad, dtype=float)
    s, c = np.sin(lat), np.cos(lat)
    den = 1.0 - WGS84_E2 * s * s
    dR_n = 3.0 * WGS84_A_M * (1.0 - WGS84_E2) * WGS84_E2 * s * c / den**2.5
    dR_e = WGS84_A_M * WGS84_E2 * s * c / den**1.5
    return dR_n, dR_e


def normal_gravity_mps2(lat_rad: ArrayLike, h_m: ArrayLike) -> FloatArray:
    """Magnitude of normal gravity (gravitation plus centrifugal) [m/s^2].

    Somigliana's formula on the ellipsoid with the second-order free-air height correction.

    Parameters
    ----------
    lat_rad : array_like, shape (...)
    h_m : array_like, shape (...)
        Ellipsoidal height [m].

    Returns
    -------
    ndarray, shape (...)
    """
    lat = np.asarray(lat_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    s2 = np.sin(lat) ** 2
    g0 = GAMMA_EQUATOR_MPS2 * (1.0 + _SOMIGLIANA_K * s2) / np.sqrt(1.0 - WGS84_E2 * s2)
    m = WGS84_OMEGA_IE_RPS**2 * WGS84_A_M**2 * WGS84_B_M / WGS84_GM_M3PS2
    return g0 * (
        1.0
        - 2.0 / WGS84_A_M * (1.0 + WGS84_F + m - 2.0 * WGS84_F * s2) * h
        + 3.0 / WGS84_A_M**2 * h * h
    )


def gravity_n(lat_rad: ArrayLike, h_m: ArrayLike) -> FloatArray:
    """Normal gravity vector in N, ``[0, 0, g]`` [m/s^2], shape ``(..., 3)``."""
    g = normal_gravity_mps2(lat_rad, h_m)
    out = np.zeros(np.shape(g) + (3,))
    out[..., 2] = g
    return out


def omega_ie_n(lat_rad: ArrayLike, omega_ie_rps: float = WGS84_OMEGA_IE_RPS) -> FloatArray:
    """Earth rate in N: ``omega_ie * [cos(lat), 0, -sin(lat)]`` [rad/s], shape ``(..., 3)``."""
    lat = np.asarray(lat_rad, dtype=float)
    out = np.zeros(lat.shape + (3,))
    out[..., 0] = omega_ie_rps * np.cos(lat)
    out[..., 2] = -omega_ie_rps * np.sin(lat)
    return out


def omega_en_n(lat_rad: ArrayLike, h_m: ArrayLike, v_n: ArrayLike) -> FloatArray:
    """Transport rate of N relative to the Earth frame, in N [rad/s].

    Parameters
    ----------
    lat_rad, h_m : array_like, shape (...)
    v_n : array_like, shape (..., 3)
        Velocity relative to the Earth, NED [m/s].

    Returns
    -------
    ndarray, shape (..., 3)
        ``[v_E/(R_E+h), -v_N/(R_N+h), -v_E tan(lat)/(R_E+h)]``.
    """
    lat = np.asarray(lat_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    v = np.asarray(v_n, dtype=float)
    R_n, R_e = radii(lat)
    out = np.empty(np.broadcast_shapes(lat.shape, h.shape, v.shape[:-1]) + (3,))
    out[..., 0] = v[..., 1] / (R_e + h)
    out[..., 1] = -v[..., 0] / (R_n + h)
    out[..., 2] = -v[..., 1] * np.tan(lat) / (R_e + h)
    return out


def position_rates(lat_rad: ArrayLike, h_m: ArrayLike, v_n: ArrayLike) -> FloatArray:
    """Time derivatives of latitude, longitude and height for a velocity ``v_n``.

    Returns
    -------
    ndarray, shape (..., 3)
        ``[dlat/dt, dlon/dt [rad/s], dh/dt [m/s]]``.
    """
    lat = np.asarray(lat_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    v = np.asarray(v_n, dtype=float)
    R_n, R_e = radii(lat)
    out = np.empty(np.broadcast_shapes(lat.shape, h.shape, v.shape[:-1]) + (3,))
    out[..., 0] = v[..., 0] / (R_n + h)
    out[..., 1] = v[..., 1] / ((R_e + h) * np.cos(lat))
    out[..., 2] = -v[..., 2]
    return out


def ned_offset_m(
    lat_ref_rad: ArrayLike, lon_ref_rad: ArrayLike, h_ref_m: ArrayLike,
    lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike,
) -> FloatArray:
    """NED offset [m] of a position from a reference one, to first order in the difference.

    ``[dlat (R_N+h), dlon (R_E+h) cos(lat), -dh]`` with the radii at the reference; exact to
    well below a millimetre for the kilometre-scale errors of the scenarios.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    lat_ref = np.asarray(lat_ref_rad, dtype=float)
    h_ref = np.asarray(h_ref_m, dtype=float)
    R_n, R_e = radii(lat_ref)
    dlat = np.asarray(lat_rad, dtype=float) - lat_ref
    dlon = np.asarray(lon_rad, dtype=float) - np.asarray(lon_ref_rad, dtype=float)
    dlon = (dlon + np.pi) % (2.0 * np.pi) - np.pi
    dh = np.asarray(h_m, dtype=float) - h_ref
    return np.stack(
        [dlat * (R_n + h_ref), dlon * (R_e + h_ref) * np.cos(lat_ref), -dh], axis=-1
    )


def offset_position(lat_rad: ArrayLike, lon_rad: ArrayLike, h_m: ArrayLike, d_ned_m: ArrayLike
                    ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A position moved by a small NED offset: the inverse of :func:`ned_offset_m`.

    ``lat + dN / (R_N + h)``, ``lon + dE / ((R_E + h) cos lat)``, ``h - dD``, with the radii
    at the start position (first order in the offset).

    Parameters
    ----------
    lat_rad, lon_rad, h_m : array_like, shape (...)
        Start position (WGS-84).
    d_ned_m : array_like, shape (..., 3)
        Offset north, east, down [m].

    Returns
    -------
    lat_rad, lon_rad, h_m : ndarray, shape (...)
    """
    lat = np.asarray(lat_rad, dtype=float)
    h = np.asarray(h_m, dtype=float)
    d = np.asarray(d_ned_m, dtype=float)
    R_n, R_e = radii(lat)
    return (lat + d[..., 0] / (R_n + h), np.asarray(lon_rad, dtype=float)
            + d[..., 1] / ((R_e + h) * np.cos(lat)), h - d[..., 2])
