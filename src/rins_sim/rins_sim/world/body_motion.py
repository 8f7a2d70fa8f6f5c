"""Body motion (truth): attitude, velocity, position, angular rate and specific force.

Three trajectories; the first two are level (roll = pitch = 0, body z along local down) at
constant height:

``stationary``
    At rest at ``(lat, lon, h)`` with heading ``heading``: ``C_nb = R_z(heading)`` (B = N for
    heading 0, the paper's case), ``v_n = 0``.
``straight_and_turn``
    Constant ground speed ``V`` along the body x-axis, repeating a cycle of a straight leg
    (constant heading, i.e. a rhumb line) of ``straight_s`` seconds followed by a level turn of
    ``turn_deg`` (positive = to the right, i.e. clockwise seen from above) at a constant yaw
    rate of ``turn_rate_dps``. The body does not bank (a ground vehicle or a ship). The yaw
    rate, and with it the acceleration ``dv_n/dt``, steps at the start and end of each turn;
    :meth:`BodyMotion.breakpoints` reports these times.

``marine``
    A ship: the track of ``straight_and_turn`` (speed ``V`` along the course, optional course
    changes: legs of ``straight_s`` joined by turns of ``turn_deg`` at ``turn_rate_dps``; no
    course change with ``turn_deg = 0``) with sea-state motion on top: roll, pitch and yaw
    oscillations ``A sin(2 pi t / T)`` about the course (the velocity stays along the
    course; the yaw oscillation is the ship's heading swinging about it) and heave
    ``h(t) = h + A_h sin(2 pi t / T_h)``. Attitude ``C_nb = R_z(course + yaw) R_y(pitch)
    R_x(roll)`` (ZYX Euler angles), ``omega_nb_b`` from the analytic Euler rates, ``dv_n/dt``
    and the heave acceleration analytic: the truth stays exact (the position is integrated
    as for ``straight_and_turn``, with the height varying).
``file``
    Positions and attitudes from a CSV, interpolated by splines
    (:mod:`rins_sim.world.trajectory_file`).

The kinematics follow Groves (2nd ed., eqs. 5.54 and 2.145 ff.) with the WGS-84 model of
:mod:`rins_sim.world.earth`::

    f_b        = C_bn (dv_n/dt + (2 omega_ie_n + omega_en_n) x v_n - g_n)
    omega_ib_b = C_bn (omega_ie_n + omega_en_n) + omega_nb_b

with ``omega_ie = 0`` when the :class:`~rins_sim.world.earth.EarthModel` has no rotation.
Latitude and longitude are integrated along the path, segment by segment, on a grid of at
most :data:`GRID_STEP_S` seconds (8-point Gauss-Legendre per step, Picard-iterated) and
interpolated with quintic Hermite polynomials from the exact first and second derivatives;
the position is accurate to about 1e-14 rad. The grid grows on demand, a whole segment at a
time, so values never depend on the order of the queries.

Times are seconds since the scenario start.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.world import earth
from rins_sim.world.earth import EarthModel
from rins_sim.world.frames import rot_z

FloatArray = NDArray[np.float64]

TRAJECTORIES: tuple[str, ...] = ("stationary", "straight_and_turn", "marine", "file")
"""Names of the body trajectories."""

GRID_STEP_S = 1.0
"""Largest step of the position-integration grid [s]."""

_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)


SEA_HARMONICS = 4
"""Harmonics of a sea-state period counted in :meth:`MarineBody.bandwidth_rps`."""


@dataclass(frozen=True)
class BodyState:
    """Body truth at a set of times.

    Attributes
    ----------
    C_nb : ndarray, shape (n, 3, 3)
        Body-to-NED DCM.
    v_n : ndarray, shape (n, 3)
        Velocity relative to the Earth, NED [m/s].
    lat_rad, lon_rad, h_m : ndarray, shape (n,)
        Geodetic latitude and longitude [rad], ellipsoidal height [m].
    """

    C_nb: FloatArray
    v_n: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray


class BodyMotion:
    """Interface of a body trajectory (see :class:`StationaryBody`, :class:`StraightAndTurn`)."""

    earth_model: EarthModel
    stationary: bool = False

    def state(self, t_s: ArrayLike) -> BodyState:
        """Attitude, velocity and position at ``t_s`` (shape (n,)) [s since start]."""
        raise NotImplementedError

    def kinematics(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Angular rate ``omega_ib_b`` [rad/s] and specific force ``f_b`` [m/s^2], (n, 3) each.

        The arrays may be read-only broadcast views for a stationary body.
        """
        raise NotImplementedError

    def breakpoints(self, t_a: float, t_b: float) -> FloatArray:
        """Times strictly inside ``(t_a, t_b)`` where the motion's rates may step, sorted."""
        return np.empty(0)

    def bandwidth_rps(self) -> float | None:
        """Angular frequency bounding the spectrum of the rates and specific force [rad/s].

        Between breakpoints, ``omega_ib_b`` and ``f_b`` hold no component above it that is
        not negligible at float64 rounding; None when the motion cannot say (then the
        sensor truth keeps its most accurate rule, see
        :meth:`rins_sim.world.imu_model.SensorTruth.nodes_for`).
        """
        return None

    def kernel_args(self, t_max_s: float) -> tuple[int, FloatArray, FloatArray, FloatArray,
                                                    FloatArray] | None:
        """Arguments of the compiled kinematics (:mod:`rins_sim.world.imu_model`), or None.

        ``(kind, parameters, grid starts, grid ends, grid values)`` for the trajectories the
        compiled path evaluates (the same operations in the same order as
        :meth:`kinematics`, so the same bits), valid for times up to ``t_max_s``; None for
        the others, which stay with :meth:`kinematics`.
        """
        return None

    def prepare(self, t_end_s: float) -> None:
        """Build now whatever the motion builds on demand for times up to ``t_end_s``.

        Afterwards no query up to ``t_end_s`` changes the object, so threads may share it
        (the values never depend on when they were built). Nothing to do by default.
        """


_NO_GRID = (np.empty(0), np.empty(0), np.empty((0, 2, 2, 3)))


@dataclass(eq=False)
class StationaryBody(BodyMotion):
    """A level body at rest.

    Attributes
    ----------
    lat_rad, lon_rad, h_m : float
        Position (geodetic [rad], ellipsoidal height [m]).
    heading_rad : float
        Yaw of the body x-axis from north towards east [rad].
    earth_model : EarthModel
    """

    lat_rad: float
    lon_rad: float
    h_m: float
    heading_rad: float = 0.0
    earth_model: EarthModel = field(default_factory=EarthModel)
    stationary: bool = True

    def __post_init__(self) -> None:
        self._C_nb = rot_z(self.heading_rad)
        w_ie_n = earth.omega_ie_n(self.lat_rad, self.earth_model.omega_ie_rps)
        g_n = earth.gravity_n(self.lat_rad, self.h_m)
        self._omega_ib_b = self._C_nb.T @ w_ie_n
        self._f_b = self._C_nb.T @ (-g_n)

    def state(self, t_s: ArrayLike) -> BodyState:
        """Attitude, velocity and position at ``t_s`` (shape (n,)) [s since start]."""
        n = np.atleast_1d(np.asarray(t_s, dtype=float)).shape[0]
        return BodyState(
            C_nb=np.repeat(self._C_nb[None], n, axis=0), v_n=np.zeros((n, 3)),
            lat_rad=np.full(n, self.lat_rad), lon_rad=np.full(n, self.lon_rad),
            h_m=np.full(n, self.h_m),
        )

    def kinematics(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``omega_ib_b = C_bn omega_ie_n`` and ``f_b = -C_bn g_n``, broadcast to (n, 3)."""
        n = np.atleast_1d(np.asarray(t_s, dtype=float)).shape[0]
        return (np.broadcast_to(self._omega_ib_b, (n, 3)), np.broadcast_to(self._f_b, (n, 3)))

    def bandwidth_rps(self) -> float:
        """0: the rates and specific force are constant [rad/s]."""
        return 0.0

    def kernel_args(self, t_max_s: float) -> tuple[int, FloatArray, FloatArray, FloatArray,
                                                    FloatArray]:
        """Kind 0: the constant ``omega_ib_b`` and ``f_b`` (see :meth:`BodyMotion.kernel_args`)."""
        return (0, np.concatenate([self._omega_ib_b, self._f_b]).astype(float), *_NO_GRID)


def euler_dcm_and_rate(roll: FloatArray, droll: FloatArray, pitch: FloatArray,
                       dpitch: FloatArray, yaw: FloatArray, dyaw: FloatArray
                       ) -> tuple[FloatArray, FloatArray]:
    """``C_nb = R_z(yaw) R_y(pitch) R_x(roll)`` and ``omega_nb_b`` from the Euler rates.

    Parameters
    ----------
    roll, droll, pitch, dpitch, yaw, dyaw : ndarray, shape (n,)
        ZYX Euler angles [rad] and their time derivatives [rad/s].

    Returns
    -------
    C_nb : ndarray, shape (n, 3, 3)
    omega_nb_b : ndarray, shape (n, 3)
        ``[droll - dyaw sin(pitch), dpitch cos(roll) + dyaw cos(pitch) sin(roll),
        -dpitch sin(roll) + dyaw cos(pitch) cos(roll)]`` [rad/s].
    """
    cf, sf = np.cos(roll), np.sin(roll)
    ct, st = np.cos(pitch), np.sin(pitch)
    cp, sp = np.cos(yaw), np.sin(yaw)
    C = np.empty(np.shape(roll) + (3, 3))
    C[..., 0, 0] = ct * cp
    C[..., 0, 1] = -cf * sp + sf * st * cp
    C[..., 0, 2] = sf * sp + cf * st * cp
    C[..., 1, 0] = ct * sp
    C[..., 1, 1] = cf * cp + sf * st * sp
    C[..., 1, 2] = -sf * cp + cf * st * sp
    C[..., 2, 0] = -st
    C[..., 2, 1] = sf * ct
    C[..., 2, 2] = cf * ct
    w = np.stack([droll - dyaw * st, dpitch * cf + dyaw * ct * sf,
                  -dpitch * sf + dyaw * ct * cf], axis=-1)
    return C, w


@dataclass(eq=False)
class StraightAndTurn(BodyMotion):
    """Level motion at constant speed: straight legs joined by constant-rate turns.

    Attributes
    ----------
    lat0_rad, lon0_rad, h_m : float
        Start position and (constant) height.
    heading0_rad : float
        Heading of the first straight leg [rad].
    speed_mps : float
        Ground speed [m/s], >= 0.
    straight_s : float
        Duration of each straight leg [s], >= 0.
    turn_rate_rps : float
        Magnitude of the yaw rate during a turn [rad/s], >= 0.
    turn_rad : float
        Heading change of each turn [rad], positive to the right.
    earth_model : EarthModel
    """

    lat0_rad: float
    lon0_rad: float
    h_m: float
    heading0_rad: float
    speed_mps: float
    straight_s: float
    turn_rate_rps: float
    turn_rad: float
    earth_model: EarthModel = field(default_factory=EarthModel)

    def __post_init__(self) -> None:
        turning = self.turn_rad != 0.0 and self.turn_rate_rps > 0.0
        self._turn_s = abs(self.turn_rad) / self.turn_rate_rps if turning else 0.0
        self._yaw_rate = float(np.sign(self.turn_rad)) * self.turn_rate_rps if turning else 0.0
        self._period = self.straight_s + self._turn_s if turning else np.inf
        if not self._period > 0.0:
            raise ValueError("straight_and_turn needs straight_s > 0 or a turn")
        # Segment grid of the position integration, extended on demand.
        self._ga = np.empty(0)
        self._gb = np.empty(0)
        self._gseg = np.empty(0, dtype=np.int64)
        self._gy = np.empty((0, 2, 2, 3))  # [interval, end a/b, lat/lon, value/d1/d2]
        self._t_end = 0.0
        self._y_end = np.array([self.lat0_rad, self.lon0_rad])
        self._seg_next = 0
        self._extend(600.0)

    # -- segments: index s = 2 * cycle + part (0 straight, 1 turn); straight-only: part 0
    def _seg_bounds(self, s: int) -> tuple[float, float]:
        if not np.isfinite(self._period):
            return (s * 3600.0, (s + 1) * 3600.0)
        cyc, part = divmod(s, 2)
        t0 = cyc * self._period + (self.straight_s if part else 0.0)
        return t0, t0 + (self._turn_s if part else self.straight_s)

    def _locate(self, t: FloatArray) -> NDArray[np.int64]:
        """Segment index (as used by :meth:`_seg_bounds`) of each time."""
        if not np.isfinite(self._period):
            return np.zeros(t.shape, dtype=np.int64)
        cyc = np.floor(t / self._period)
        rem = t - cyc * self._period
        part = (rem >= self.straight_s).astype(np.int64)
        return 2 * cyc.astype(np.int64) + part

    def _heading(self, t: FloatArray, seg: NDArray[np.int64]) -> tuple[FloatArray, FloatArray]:
        """Heading [rad] and yaw rate [rad/s] evaluated with the formulas of segment ``seg``."""
        if not np.isfinite(self._period):
            return np.full(t.shape, self.heading0_rad), np.zeros(t.shape)
        cyc = seg // 2
        part = seg % 2
        t_turn = cyc * self._period + self.straight_s
        rate = np.where(part == 1, self._yaw_rate, 0.0)
        psi = self.heading0_rad + cyc * self.turn_rad + rate * (t - t_turn)
        return psi, rate

    def _vel_acc(self, t: FloatArray, seg: NDArray[np.int64]
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        psi, rate = self._heading(t, seg)
        c, s = np.cos(psi), np.sin(psi)
        V = self.speed_mps
        v_n = np.stack([V * c, V * s, np.zeros_like(c)], axis=-1)
        a_n = np.stack([-V * rate * s, V * rate * c, np.zeros_like(c)], axis=-1)
        return psi, rate, v_n, a_n

    def _height(self, t: FloatArray) -> tuple[FloatArray | float, FloatArray | float]:
        """Height [m] and its rate [m/s] (constant here; the ship heaves)."""
        return self.h_m, 0.0

    def _pos_derivs(self, t: FloatArray, seg: NDArray[np.int64], lat: FloatArray
                    ) -> tuple[FloatArray, FloatArray]:
        """First and second time derivatives of (lat, lon), shape (n, 2) each."""
        _, _, v, a = self._vel_acc(t, seg)
        h, dh = self._height(t)
        R_n, R_e = earth.radii(lat)
        dR_n, dR_e = earth.radii_lat_derivatives(lat)
        cl, sl = np.cos(lat), np.sin(lat)
        rn, re = R_n + h, (R_e + h) * cl
        dlat = v[:, 0] / rn
        dlon = v[:, 1] / re
        ddlat = a[:, 0] / rn - v[:, 0] * (dR_n * dlat + dh) / rn**2
        dre = (dR_e * dlat + dh) * cl - (R_e + h) * sl * dlat
        ddlon = a[:, 1] / re - v[:, 1] * dre / re**2
        return np.stack([dlat, dlon], axis=-1), np.stack([ddlat, ddlon], axis=-1)

    def _integrate_segment(self, s: int, t0: float, t1: float, y0: FloatArray
                           ) -> tuple[FloatArray, FloatArray]:
        """Grid of one segment: edges (m + 1,) and [edge, lat/lon, value/d1/d2] (m + 1, 2, 3).

        Picard iteration over the whole segment: 8-point Gauss-Legendre increments per step
        with the latitude at the nodes from the quintic Hermite interpolant of the previous
        iterate (the latitude dependence of the rates is weak, so a few passes converge to
        rounding).
        """
        n_sub = max(1, int(np.ceil((t1 - t0) / GRID_STEP_S - 1e-9)))
        edges = t0 + (t1 - t0) * np.arange(n_sub + 1) / n_sub
        a, b = edges[:-1], edges[1:]
        half = 0.5 * (b - a)
        tn = (a[:, None] + half[:, None] * (_GL8_X[None, :] + 1.0)).ravel()
        seg_e = np.full(n_sub + 1, s, dtype=np.int64)
        seg_n = np.full(tn.shape, s, dtype=np.int64)
        lat_e = np.full(n_sub + 1, y0[0])
        lat_n = np.full(tn.shape, y0[0])
        for it in range(5):
            d1e, d2e = self._pos_derivs(edges, seg_e, lat_e)
            if it > 0:
                ya = np.stack([lat_e[:-1], d1e[:-1, 0], d2e[:-1, 0]], axis=-1)
                yb = np.stack([lat_e[1:], d1e[1:, 0], d2e[1:, 0]], axis=-1)
                lat_n = _hermite5(np.repeat(ya, 8, axis=0), np.repeat(yb, 8, axis=0),
                                  np.repeat(a, 8), np.repeat(b, 8), tn)
            d1n, _ = self._pos_derivs(tn, seg_n, lat_n)
            inc = half[:, None] * np.einsum("k,nkc->nc", _GL8_W, d1n.reshape(n_sub, 8, 2))
            y_e = np.concatenate([y0[None, :], y0[None, :] + np.cumsum(inc, axis=0)])
            lat_e = y_e[:, 0]
        d1e, d2e = self._pos_derivs(edges, seg_e, lat_e)
        return edges, np.stack([y_e, d1e, d2e], axis=-1)

    def _extend(self, t_needed: float) -> None:
        """Integrate the position grid, whole segments at a time, up to at least ``t_needed``."""
        ga, gb, gs, gy = [self._ga], [self._gb], [self._gseg], [self._gy]
        y = self._y_end
        while self._t_end <= t_needed:
            s = self._seg_next
            t0, t1 = self._seg_bounds(s)
            self._seg_next += 1
            if not t1 > t0:
                continue
            edges, ye = self._integrate_segment(s, t0, t1, y)
            ga.append(edges[:-1])
            gb.append(edges[1:])
            gs.append(np.full(edges.size - 1, s, dtype=np.int64))
            gy.append(np.stack([ye[:-1], ye[1:]], axis=1))
            y = ye[-1, :, 0]
            self._t_end = t1
        self._ga = np.concatenate(ga)
        self._gb = np.concatenate(gb)
        self._gseg = np.concatenate(gs)
        self._gy = np.concatenate(gy)
        self._y_end = y

    def prepare(self, t_end_s: float) -> None:
        """Integrate the position grid beyond ``t_end_s`` (:meth:`BodyMotion.prepare`)."""
        self._position(np.array([max(0.0, t_end_s)]))

    def _position(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        if t.size and (np.max(t) >= self._t_end):
            self._extend(max(float(np.max(t)), 2.0 * self._t_end))
        if t.size and np.min(t) < 0.0:
            raise ValueError("straight_and_turn is defined for t >= 0 only")
        i = np.clip(np.searchsorted(self._ga, t, side="right") - 1, 0, len(self._ga) - 1)
        a, b = self._ga[i], self._gb[i]
        lat = _hermite5(self._gy[i, 0, 0], self._gy[i, 1, 0], a, b, t)
        lon = _hermite5(self._gy[i, 0, 1], self._gy[i, 1, 1], a, b, t)
        return lat, lon

    def state(self, t_s: ArrayLike) -> BodyState:
        """Attitude, velocity and position at ``t_s`` (shape (n,)) [s since start, >= 0]."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        seg = self._locate(t)
        psi, _, v_n, _ = self._vel_acc(t, seg)
        lat, lon = self._position(t)
        return BodyState(C_nb=rot_z(psi), v_n=v_n, lat_rad=lat, lon_rad=lon,
                         h_m=np.full(t.shape, self.h_m))

    def kinematics(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``omega_ib_b`` [rad/s] and ``f_b`` [m/s^2] at ``t_s``, shape (n, 3) each."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        seg = self._locate(t)
        psi, rate, v_n, a_n = self._vel_acc(t, seg)
        lat, _ = self._position(t)
        h = np.full(t.shape, self.h_m)
        w_ie = earth.omega_ie_n(lat, self.earth_model.omega_ie_rps)
        w_en = earth.omega_en_n(lat, h, v_n)
        g_n = earth.gravity_n(lat, h)
        f_n = a_n + np.cross(2.0 * w_ie + w_en, v_n) - g_n
        w_in = w_ie + w_en
        c, s = np.cos(psi), np.sin(psi)
        # C_bn = R_z(psi)^T
        omega = np.stack([c * w_in[:, 0] + s * w_in[:, 1], -s * w_in[:, 0] + c * w_in[:, 1],
                          w_in[:, 2] + rate], axis=-1)
        f_b = np.stack([c * f_n[:, 0] + s * f_n[:, 1], -s * f_n[:, 0] + c * f_n[:, 1],
                        f_n[:, 2]], axis=-1)
        return omega, f_b

    def breakpoints(self, t_a: float, t_b: float) -> FloatArray:
        """Turn entries and exits strictly inside ``(t_a, t_b)``, sorted [s]."""
        if not np.isfinite(self._period) or not t_b > t_a:
            return np.empty(0)
        cycles = np.arange(np.floor(t_a / self._period), np.floor(t_b / self._period) + 1.0)
        times = np.concatenate([cycles * self._period, cycles * self._period + self.straight_s])
        return np.unique(times[(times > t_a) & (times < t_b)])

    def bandwidth_rps(self) -> float:
        """The turn rate: the body frame turns at it (transport rates are far slower) [rad/s]."""
        return abs(self._yaw_rate)


@dataclass(eq=False)
class MarineBody(StraightAndTurn):
    """A ship on a course with sea-state roll, pitch, yaw and heave (module docstring).

    Attributes
    ----------
    lat0_rad, lon0_rad, h_m, heading0_rad, speed_mps, straight_s, turn_rate_rps, turn_rad
        The track, as :class:`StraightAndTurn` (``h_m`` is the mean height).
    roll_amp_rad, pitch_amp_rad, yaw_amp_rad : float
        Oscillation amplitudes [rad].
    roll_period_s, pitch_period_s, yaw_period_s : float
        Their periods [s], > 0.
    heave_amp_m, heave_period_s : float
        Heave amplitude [m] and period [s], > 0.
    earth_model : EarthModel
    """

    roll_amp_rad: float = 0.0
    roll_period_s: float = 10.0
    pitch_amp_rad: float = 0.0
    pitch_period_s: float = 7.0
    yaw_amp_rad: float = 0.0
    yaw_period_s: float = 12.0
    heave_amp_m: float = 0.0
    heave_period_s: float = 8.0

    def bandwidth_rps(self) -> float:
        """The turn rate plus :data:`SEA_HARMONICS` times the fastest sea-state frequency.

        The oscillating angles enter the rates through their sines and cosines, whose
        harmonics fall off as Bessel functions of the amplitude (at most 45 deg).
        """
        periods = (self.roll_period_s, self.pitch_period_s, self.yaw_period_s,
                   self.heave_period_s)
        return abs(self._yaw_rate) + SEA_HARMONICS * 2.0 * np.pi / min(periods)

    @staticmethod
    def _osc(amp: float, period: float, t: FloatArray
             ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``A sin(w t)`` and its first two derivatives."""
        w = 2.0 * np.pi / period
        s, c = np.sin(w * t), np.cos(w * t)
        return amp * s, amp * w * c, -amp * w * w * s

    def _height(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        z, dz, _ = self._osc(self.heave_amp_m, self.heave_period_s, t)
        return self.h_m + z, dz

    def _vel_acc(self, t: FloatArray, seg: NDArray[np.int64]
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        psi, rate, v_n, a_n = super()._vel_acc(t, seg)
        _, dz, ddz = self._osc(self.heave_amp_m, self.heave_period_s, t)
        v_n[:, 2] = -dz
        a_n[:, 2] = -ddz
        return psi, rate, v_n, a_n

    def _attitude(self, t: FloatArray, seg: NDArray[np.int64]
                  ) -> tuple[FloatArray, FloatArray]:
        """``C_nb`` (n, 3, 3) and ``omega_nb_b`` (n, 3) [rad/s]."""
        course, course_rate = self._heading(t, seg)
        phi, dphi, _ = self._osc(self.roll_amp_rad, self.roll_period_s, t)
        th, dth, _ = self._osc(self.pitch_amp_rad, self.pitch_period_s, t)
        yo, dyo, _ = self._osc(self.yaw_amp_rad, self.yaw_period_s, t)
        return euler_dcm_and_rate(phi, dphi, th, dth, course + yo, course_rate + dyo)

    def state(self, t_s: ArrayLike) -> BodyState:
        """Attitude, velocity and position at ``t_s`` (shape (n,)) [s since start, >= 0]."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        seg = self._locate(t)
        _, _, v_n, _ = self._vel_acc(t, seg)
        lat, lon = self._position(t)
        C, _ = self._attitude(t, seg)
        return BodyState(C_nb=C, v_n=v_n, lat_rad=lat, lon_rad=lon, h_m=self._height(t)[0])

    def kernel_args(self, t_max_s: float) -> tuple[int, FloatArray, FloatArray, FloatArray,
                                                    FloatArray] | None:
        """Kind 1: the ship (see :meth:`BodyMotion.kernel_args`); None for a subclass."""
        if type(self) is not MarineBody:
            return None
        self._position(np.array([max(0.0, t_max_s)]))  # the grid reaches t_max_s
        par = np.array([
            self.heading0_rad, self.turn_rad, self._yaw_rate, self._period, self.straight_s,
            self.speed_mps, self.h_m, self.earth_model.omega_ie_rps,
            self.roll_amp_rad, 2.0 * np.pi / self.roll_period_s,
            self.pitch_amp_rad, 2.0 * np.pi / self.pitch_period_s,
            self.yaw_amp_rad, 2.0 * np.pi / self.yaw_period_s,
            self.heave_amp_m, 2.0 * np.pi / self.heave_period_s], dtype=float)
        return 1, par, self._ga, self._gb, self._gy

    def kinematics(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """``omega_ib_b`` [rad/s] and ``f_b`` [m/s^2] at ``t_s``, shape (n, 3) each."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        seg = self._locate(t)
        _, _, v_n, a_n = self._vel_acc(t, seg)
        lat, _ = self._position(t)
        h = self._height(t)[0]
        C, w_nb = self._attitude(t, seg)
        w_ie = earth.omega_ie_n(lat, self.earth_model.omega_ie_rps)
        w_en = earth.omega_en_n(lat, h, v_n)
        f_n = a_n + np.cross(2.0 * w_ie + w_en, v_n) - earth.gravity_n(lat, h)
        omega = np.einsum("nji,nj->ni", C, w_ie + w_en) + w_nb
        return omega, np.einsum("nji,nj->ni", C, f_n)


def _hermite5(ya: FloatArray, yb: FloatArray, a: ArrayLike, b: ArrayLike, t: ArrayLike
              ) -> FloatArray:
    """Quintic Hermite interpolation from value, first and second derivative at both ends.

    ``ya``, ``yb`` have shape (..., 3) = (value, d/dt, d2/dt2); ``a``, ``b``, ``t`` broadcast.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    H = b - a
    u = (np.asarray(t, dtype=float) - a) / H
    u2, u3 = u * u, u * u * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    h1 = u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2
    h2 = 0.5 * u2 - 1.5 * u3 + 1.5 * u3 * u - 0.5 * u3 * u2
    h3 = 1.0 - h0
    h4 = -4.0 * u3 + 7.0 * u3 * u - 3.0 * u3 * u2
    h5 = 0.5 * u3 - u3 * u + 0.5 * u3 * u2
    return (ya[..., 0] * h0 + ya[..., 1] * H * h1 + ya[..., 2] * H * H * h2
            + yb[..., 0] * h3 + yb[..., 1] * H * h4 + yb[..., 2] * H * H * h5)
