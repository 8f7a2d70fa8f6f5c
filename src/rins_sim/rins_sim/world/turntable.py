"""Turntable motion (truth) and the encoder model.

The table carries the IMU sensor frame S relative to the body frame B on one or two axes,
ordered outer (fixed to B) to inner (carrying S)::

    C_bs(t) = R(axis_outer, theta_outer(t)) @ R(axis_inner, theta_inner(t))

with ``R(a, theta)`` the right-handed rotation of :func:`rins_sim.world.frames.rot_axis` (the
paper's eq. (12) for ``a = x``). The axes are sensor axes (x, y or z); the outer axis is the
same axis in B and in the outer gimbal, the inner axis the same in the gimbal and in S.

Every scheme is a *piecewise-constant-acceleration* profile, periodic in time: within a
segment each axis turns with a constant angular acceleration (zero for every scheme unless
``max_accel_dps2 > 0``: then the rate is constant and may step at a segment boundary, an
infinite acceleration). Angles (quadratic in time) and rates (linear) are therefore exact
closed forms at any time, and the boundaries are reported by
:meth:`TurntableMotion.breakpoints` so that integrals over a sampling interval can be split
there and stay exact.

Turntable dynamics (``max_accel_dps2 > 0``, indexing schemes): every move of ``|step|``
degrees follows a trapezoidal rate profile, accelerating at ``max_accel_dps2`` to
``rate_dps``, cruising, and decelerating at the same magnitude to rest; a move too short to
reach ``rate_dps`` (``|step| < rate^2 / accel``) is triangular with a peak rate
``sqrt(accel |step|)``. The move lasts ``|step| / rate + rate / accel`` (trapezoid) or
``2 sqrt(|step| / accel)`` (triangle). The encoder sees this profile.

Schemes (``scheme``):

``none``
    The IMU is fixed to the body at ``start_angle_deg`` about ``axis`` (a CINS).
``continuous``
    ``theta(t) = start + Omega t`` about ``axis``, ``Omega = rate_dps``.
``reversing``
    ``+Omega`` for ``reverse_every_revs`` revolutions, then ``-Omega`` back for as many, and
    so on: a triangle wave between ``start`` and ``start + 360 deg * reverse_every_revs``.
``indexing``
    Dwell ``dwell_s`` at the current position, then turn at ``rate_dps`` to the next one, and
    repeat; the first dwell starts at t = 0 at the start angle. The standard sequences are:

    * ``positions = 2``: 0 -> 180 (+180 deg), dwell, 180 -> 0 (-180 deg), dwell. The
      reversal returns the cable and cancels the rotation-axis scale-factor term.
    * ``positions = 4``: the classic four-position sequence with reversal,
      0 -> 180 (+180), 180 -> 270 (+90), 270 -> 90 (-180), 90 -> 0 (-90): every position is
      visited once per cycle and each direction of rotation covers 270 deg.
    * ``positions = 8`` (``index_axes`` 0 or 2): a two-axis sequence (outer ``axis``, inner
      ``inner_axis``), (outer, inner) = (0, 0) -> (180, 0) -> (180, 180) -> (0, 180) ->
      (0, 0) by outer +180, inner +180, outer -180, inner -180, then the mirror sequence
      inner +180, outer +180, inner -180, outer -180: eight dwells per cycle, every
      orientation entered from both directions, only one axis moving at a time.
    * ``positions = 8``, ``index_axes = 1``: the single-axis eight-position sequence with
      reversal, the four-position sequence above followed by its mirror image,
      0 -> 180 (+180), -> 270 (+90), -> 90 (-180), -> 0 (-90), then 0 -> 180 (-180),
      -> 90 (-90), -> 270 (+180), -> 0 (+90): each of the positions 0, 90, 180, 270 is
      visited twice per cycle, entered once from each direction, and both halves return to
      the start, so the rotation-axis scale factor cancels over a cycle.
    * ``positions = 16``: the dual-axis sixteen-position sequence that the rotation-modulation
      literature uses as its reference (:data:`DUAL_AXIS_16_IMU_STEPS`; Yan Gongmin's PSINS
      toolbox, Northwestern Polytechnical University, demo ``test_RSINS_2_axis.m``, the
      sequence before its "improved-16" reordering; the 16-position baseline of Chen et al.,
      "Enhanced Dual-Axis Rotation Modulation Scheme for Inertial Navigation Systems Using a
      64-Position Approach", Sensors 26(6):1796, 2026). Sixteen +-180 deg turns alternate
      between the two axes, defined about the *IMU's own* axes: A = ``axis``,
      B = ``inner_axis``::

          A+ B- A+ B- B- A+ B- A+   A- B+ A- B+ B+ A- B+ A-

      The second half is the first with every direction reversed, so every constant gyro
      and accelerometer bias on all three axes is modulated to zero mean over a cycle and
      the scale-factor terms excited by the turns cancel between the halves. On a gimbal
      (outer ``axis`` fixed in B, inner ``inner_axis`` carrying S) a turn about the IMU's
      inner axis is an inner-gimbal turn; a turn about the IMU's A axis is an outer-gimbal
      turn whose sign flips while the inner gimbal stands at 180 deg (the IMU's A axis then
      points along -A of the gimbal): :func:`gimbal_steps` does this conversion, and
      docs/rotation-schemes.md lists the sixteen orientations.
``two_axis``
    Both axes turn continuously, the outer at ``rate_dps`` about ``axis``, the inner at
    ``inner_rate_dps`` about ``inner_axis`` (coning of the sensor frame).

The time argument of every function is the time since the start of the scenario [s]
(``t = stamp - epoch``); the profiles extend periodically to negative times.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.world.frames import AXIS_INDEX, axis_unit, rot_axis

if TYPE_CHECKING:
    from rins_sim.world.scenario import TurntableConfig

FloatArray = NDArray[np.float64]

SCHEMES: tuple[str, ...] = ("none", "continuous", "reversing", "indexing", "two_axis")
"""Names of the rotation schemes."""

DUAL_AXIS_16_IMU_STEPS: tuple[tuple[int, float], ...] = (
    (0, 180.0), (1, -180.0), (0, 180.0), (1, -180.0),
    (1, -180.0), (0, 180.0), (1, -180.0), (0, 180.0),
    (0, -180.0), (1, 180.0), (0, -180.0), (1, 180.0),
    (1, 180.0), (0, -180.0), (1, 180.0), (0, -180.0),
)
"""The dual-axis 16-position sequence as turns about the IMU's own axes (0 = A = ``axis``,
1 = B = ``inner_axis``), PSINS ``test_RSINS_2_axis.m`` (module docstring)."""


def gimbal_steps(imu_steps: tuple[tuple[int, float], ...]) -> tuple[tuple[int, float], ...]:
    """Turns about the IMU's axes as gimbal turns (0 = outer, 1 = inner; +-180 deg steps).

    A turn about the IMU's inner axis is an inner-gimbal turn. A turn about the IMU's outer
    axis A is an outer-gimbal turn of the opposite sign while the inner angle is 180 deg
    (mod 360): ``R(B, pi) R(A, d) = R(A, -d) R(B, pi)`` for perpendicular A and B.

    Raises
    ------
    ValueError
        If an outer turn happens at an inner angle that is not a multiple of 180 deg.
    """
    inner = 0.0
    out = []
    for ax, step in imu_steps:
        if ax == 1:
            out.append((1, step))
            inner += step
            continue
        r = inner % 360.0
        if r not in (0.0, 180.0):
            raise ValueError(f"outer turn at inner angle {inner} deg: not a gimbal motion")
        out.append((0, step if r == 0.0 else -step))
    return tuple(out)


INDEX_STEPS_DEG: dict[int, tuple[tuple[int, float], ...]] = {
    2: ((0, 180.0), (0, -180.0)),
    4: ((0, 180.0), (0, 90.0), (0, -180.0), (0, -90.0)),
    8: (
        (0, 180.0), (1, 180.0), (0, -180.0), (1, -180.0),
        (1, 180.0), (0, 180.0), (1, -180.0), (0, -180.0),
    ),
    16: gimbal_steps(DUAL_AXIS_16_IMU_STEPS),
}
"""Indexing sequences: ``positions -> ((axis number, step [deg]), ...)``, 0 = outer."""

SINGLE_AXIS_8_STEPS_DEG: tuple[tuple[int, float], ...] = (
    (0, 180.0), (0, 90.0), (0, -180.0), (0, -90.0),
    (0, -180.0), (0, -90.0), (0, 180.0), (0, 90.0),
)
"""The single-axis eight-position sequence with reversal (``positions 8, index_axes 1``)."""

INDEX_POSITIONS: tuple[int, ...] = (2, 4, 8, 16)
"""Allowed ``positions`` of ``indexing``."""


def index_sequence(positions: int, index_axes: int = 0) -> tuple[tuple[int, float], ...]:
    """The gimbal steps of an indexing sequence and its number of axes.

    Parameters
    ----------
    positions : {2, 4, 8, 16}
    index_axes : {0, 1, 2}
        0 = the sequence's own (one axis for 2 and 4, two for 8 and 16); 1 with 8 positions
        selects the single-axis eight-position sequence with reversal.

    Returns
    -------
    tuple of (axis number, step [deg])
        0 = outer; the number of axes is ``1 + max(axis number)``.

    Raises
    ------
    ValueError
        For an unknown combination.
    """
    if positions not in INDEX_STEPS_DEG:
        raise ValueError(f"positions must be one of 2, 4, 8, 16, not {positions!r}")
    own = 1 if positions in (2, 4) else 2
    if index_axes not in (0, 1, 2):
        raise ValueError(f"index_axes must be 0, 1 or 2, not {index_axes!r}")
    if index_axes in (0, own):
        return INDEX_STEPS_DEG[positions]
    if positions == 8 and index_axes == 1:
        return SINGLE_AXIS_8_STEPS_DEG
    raise ValueError(f"index_axes {index_axes} is not available with {positions} positions "
                     "(1 axis: 2, 4 or 8 positions; 2 axes: 8 or 16)")


def move_profile(step_rad: float, rate_rps: float, accel_rps2: float
                 ) -> list[tuple[float, float, float]]:
    """Segments ``(duration [s], start rate [rad/s], acceleration [rad/s^2])`` of one move.

    ``accel_rps2 = 0`` is an instantaneous rate step (one constant-rate segment); otherwise a
    trapezoid (or a triangle when the move is too short to reach ``rate_rps``), signed like
    ``step_rad``.
    """
    sgn = 1.0 if step_rad >= 0.0 else -1.0
    ang = abs(step_rad)
    if accel_rps2 <= 0.0:
        return [(ang / rate_rps, sgn * rate_rps, 0.0)]
    if ang >= rate_rps * rate_rps / accel_rps2:
        t_acc = rate_rps / accel_rps2
        t_cruise = (ang - rate_rps * t_acc) / rate_rps
        peak = rate_rps
    else:
        t_acc = float(np.sqrt(ang / accel_rps2))
        t_cruise = 0.0
        peak = accel_rps2 * t_acc
    return [(t_acc, 0.0, sgn * accel_rps2), (t_cruise, sgn * peak, 0.0),
            (t_acc, sgn * peak, -sgn * accel_rps2)]


def rotate_axis_vectors(axis: str, angle: ArrayLike, v: ArrayLike, inverse: bool) -> FloatArray:
    """Apply ``R(axis, angle)`` (or its transpose) to vectors without building matrices.

    Parameters
    ----------
    axis : {"x", "y", "z"}
    angle : array_like, shape (n,)
        Rotation angles [rad].
    v : array_like, shape (n, 3) or (3,)
        Vectors, broadcast against ``angle``.
    inverse : bool
        Apply ``R(axis, angle).T`` instead of ``R(axis, angle)``.

    Returns
    -------
    ndarray, shape (n, 3)
        Computed element-wise in a fixed order, so each row depends only on its own inputs.
    """
    a = np.asarray(angle, dtype=float)
    vv = np.asarray(v, dtype=float)
    i = AXIS_INDEX[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    c = np.cos(a)
    s = np.sin(a)
    if inverse:
        s = -s
    out = np.empty(a.shape + (3,))
    vj = vv[..., j]
    vk = vv[..., k]
    out[..., i] = vv[..., i]
    out[..., j] = c * vj - s * vk
    out[..., k] = s * vj + c * vk
    return out


@dataclass(frozen=True, eq=False)
class TurntableMotion:
    """Exact motion of a one- or two-axis turntable (truth).

    Attributes
    ----------
    scheme : str
        One of :data:`SCHEMES`.
    axes : tuple of str
        Table axes, outer to inner (``("x",)`` or e.g. ``("z", "x")``).
    start_rad : ndarray, shape (n_axes,)
        Angles at t = 0 [rad].
    period_s : float
        Period of the profile [s]; ``inf`` for a uniform (constant-rate) profile.
    advance_rad : ndarray, shape (n_axes,)
        Angle gained per period [rad].
    seg_start_s : ndarray, shape (m,)
        Start of each segment within the period [s], ``seg_start_s[0] == 0``.
    seg_rate_rps : ndarray, shape (m, n_axes)
        Axis rates in each segment [rad/s].
    seg_angle_rad : ndarray, shape (m, n_axes)
        Axis angles at the start of each segment, relative to the start of the period [rad].
    seg_accel_rps2 : ndarray, shape (m, n_axes) or None
        Axis accelerations in each segment [rad/s^2] (``seg_rate_rps`` is then the rate at
        the start of the segment); None for a piecewise-constant-rate profile.
    """

    scheme: str
    axes: tuple[str, ...]
    start_rad: FloatArray
    period_s: float
    advance_rad: FloatArray
    seg_start_s: FloatArray
    seg_rate_rps: FloatArray
    seg_angle_rad: FloatArray
    seg_accel_rps2: FloatArray | None = None

    @property
    def n_axes(self) -> int:
        """Number of table axes (1 or 2)."""
        return len(self.axes)

    @property
    def axis_units(self) -> FloatArray:
        """Unit vectors of the axes, outer to inner, shape (n_axes, 3)."""
        return np.stack([axis_unit(a) for a in self.axes])

    @property
    def uniform(self) -> bool:
        """True when every axis turns at one constant rate for all time (no breakpoints)."""
        return not np.isfinite(self.period_s)

    def _locate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.intp]]:
        cyc = np.floor(t / self.period_s)
        rem = t - cyc * self.period_s
        j = np.searchsorted(self.seg_start_s, rem, side="right") - 1
        j = np.clip(j, 0, len(self.seg_start_s) - 1)
        return cyc, rem, j

    def angles(self, t_s: ArrayLike) -> FloatArray:
        """Axis angles [rad], unwrapped (continuous in time).

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].

        Returns
        -------
        ndarray, shape (n, n_axes)
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.uniform:
            return self.start_rad[None, :] + self.seg_rate_rps[0][None, :] * t[:, None]
        cyc, rem, j = self._locate(t)
        tau = (rem - self.seg_start_s[j])[:, None]
        out = (
            self.start_rad[None, :]
            + cyc[:, None] * self.advance_rad[None, :]
            + self.seg_angle_rad[j]
            + self.seg_rate_rps[j] * tau
        )
        if self.seg_accel_rps2 is not None:
            out = out + 0.5 * self.seg_accel_rps2[j] * tau * tau
        return out

    def rates(self, t_s: ArrayLike) -> FloatArray:
        """Axis rates [rad/s] (right-continuous at the rate steps).

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].

        Returns
        -------
        ndarray, shape (n, n_axes)
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.uniform:
            return np.repeat(self.seg_rate_rps[:1], t.shape[0], axis=0)
        _, rem, j = self._locate(t)
        if self.seg_accel_rps2 is None:
            return self.seg_rate_rps[j]
        return self.seg_rate_rps[j] + self.seg_accel_rps2[j] * (rem - self.seg_start_s[j])[:, None]

    def C_bs(self, t_s: ArrayLike) -> FloatArray:
        """Sensor-to-body DCM ``C_bs`` (the paper's ``T^BS``).

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].

        Returns
        -------
        ndarray, shape (n, 3, 3)
        """
        return dcm_from_angles(self.axes, self.angles(t_s))

    def omega_bs_s(self, t_s: ArrayLike) -> FloatArray:
        """Table rate: angular rate of S relative to B, in S [rad/s].

        ``rate_inner * a_inner + rate_outer * R(a_inner, theta_inner)^T a_outer``, so that
        ``dC_bs/dt = C_bs [omega_bs_s x]``.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].

        Returns
        -------
        ndarray, shape (n, 3)
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        return omega_bs_from_angles(self.axes, self.angles(t), self.rates(t))

    def sensor_from_body(self, t_s: ArrayLike, v_b: ArrayLike) -> FloatArray:
        """``C_sb(t) v_b`` computed axis by axis (fast, row-independent).

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].
        v_b : array_like, shape (n, 3) or (3,)
            Vectors in B.

        Returns
        -------
        ndarray, shape (n, 3)
            The vectors in S.
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        ang = self.angles(t)
        out = np.broadcast_to(np.asarray(v_b, dtype=float), t.shape + (3,))
        for i, ax in enumerate(self.axes):
            out = rotate_axis_vectors(ax, ang[:, i], out, inverse=True)
        return out

    def to_sensor(self, t_s: ArrayLike, *v_b: ArrayLike) -> tuple[list[FloatArray], FloatArray]:
        """Several body vectors in S and the table rate, sharing one angle evaluation.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].
        *v_b : array_like, shape (n, 3) or (3,)
            Vectors in B.

        Returns
        -------
        v_s : list of ndarray, shape (n, 3)
            ``C_sb(t) v_b`` for each input, computed element-wise in a fixed order.
        omega_bs_s : ndarray, shape (n, 3)
            Table rate (see :meth:`omega_bs_s`).
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        comps = []
        for v in v_b:
            vv = np.broadcast_to(np.asarray(v, dtype=float), t.shape + (3,))
            comps.append((vv[:, 0], vv[:, 1], vv[:, 2]))
        out, w = self.to_sensor_components(t, *comps)
        n = t.shape[0]
        stacked = [np.stack([np.broadcast_to(c, (n,)) for c in v], axis=1) for v in out]
        return stacked, np.stack([np.broadcast_to(c, (n,)) for c in w], axis=1)

    def to_sensor_components(
        self, t: FloatArray, *v_b: tuple[FloatArray, FloatArray, FloatArray]
    ) -> tuple[list[tuple[FloatArray, ...]], tuple[FloatArray, ...]]:
        """Component-wise :meth:`to_sensor` (fast path of the IMU generator).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Time since the scenario start [s].
        *v_b : tuple of three ndarray, shape (n,) each (or broadcastable)
            x, y, z components of vectors in B.

        Returns
        -------
        v_s : list of tuple of three ndarray, shape (n,)
            Components of ``C_sb(t) v_b``; every element depends only on its own inputs.
        omega_bs_s : tuple of three ndarray or float
            Components of the table rate in S [rad/s].
        """
        ang = self.angles(t)
        out = [tuple(v) for v in v_b]
        for i, ax in enumerate(self.axes):
            if self.uniform and self.seg_rate_rps[0, i] == 0.0 and self.start_rad[i] == 0.0:
                continue
            c = np.cos(ang[:, i])
            s = np.sin(ang[:, i])
            a = AXIS_INDEX[ax]
            j, k = (a + 1) % 3, (a + 2) % 3
            for m, v in enumerate(out):
                r = [v[0], v[1], v[2]]
                r[j] = c * v[j] + s * v[k]
                r[k] = c * v[k] - s * v[j]
                out[m] = tuple(r)
        rates = self.rates(t)
        if len(self.axes) == 1:
            w: list[FloatArray | float] = [0.0, 0.0, 0.0]
            w[AXIS_INDEX[self.axes[0]]] = rates[:, 0]
        else:
            wo = omega_bs_from_angles(self.axes, ang, rates)
            w = [wo[:, 0], wo[:, 1], wo[:, 2]]
        return out, tuple(w)  # type: ignore[return-value]

    def max_rate_rps(self) -> float:
        """Largest sum over the axes of the rate magnitudes, over the profile [rad/s].

        The sensor frame turns at most this fast against the body (the frequency the table
        adds to the sensor-frame signals).
        """
        rate = np.abs(self.seg_rate_rps)
        if self.seg_accel_rps2 is not None and self.seg_start_s.shape[0] > 0:
            ends = np.append(self.seg_start_s[1:], self.period_s) - self.seg_start_s
            ends = np.where(np.isfinite(ends), ends, 0.0)
            rate = np.maximum(rate, np.abs(self.seg_rate_rps
                                           + self.seg_accel_rps2 * ends[:, None]))
        return float(np.max(np.sum(rate, axis=1))) if rate.size else 0.0

    def kernel_args(self) -> tuple[NDArray[np.int64], FloatArray, FloatArray, FloatArray,
                                   FloatArray, FloatArray, FloatArray]:
        """Arguments of the compiled sensor truth (:mod:`rins_sim.world.imu_model`).

        Returns
        -------
        flags : ndarray of int64, shape (2 + 2 n_axes,)
            ``[n_axes, uniform, axis index per axis..., skip per axis...]`` (skip: an axis
            :meth:`to_sensor_components` does not rotate by).
        scalars : ndarray, shape (2,)
            ``[period_s, has_accel]``.
        start_rad, advance_rad : ndarray, shape (n_axes,)
        seg_start_s : ndarray, shape (m,)
        seg_rate_rps, seg_angle_rad, seg_accel_rps2 : ndarray, shape (m, n_axes)
            (zeros for the accelerations of a piecewise-constant-rate profile).
        """
        n = self.n_axes
        skip = [int(self.uniform and self.seg_rate_rps[0, i] == 0.0 and self.start_rad[i] == 0.0)
                for i in range(n)]
        flags = np.array([n, int(self.uniform), *(AXIS_INDEX[a] for a in self.axes), *skip],
                         dtype=np.int64)
        acc = (np.zeros_like(self.seg_rate_rps) if self.seg_accel_rps2 is None
               else self.seg_accel_rps2)
        c = np.ascontiguousarray
        return (flags, np.array([self.period_s, float(self.seg_accel_rps2 is not None)]),
                c(self.start_rad, dtype=float), c(self.advance_rad, dtype=float),
                c(self.seg_start_s, dtype=float), c(self.seg_rate_rps, dtype=float),
                c(self.seg_angle_rad, dtype=float), c(acc, dtype=float))

    def breakpoints(self, t_a: float, t_b: float) -> FloatArray:
        """Times strictly inside ``(t_a, t_b)`` where a table rate may step.

        Returns
        -------
        ndarray, shape (m,)
            Sorted times since the scenario start [s]; empty for a uniform profile.
        """
        if self.uniform or not t_b > t_a:
            return np.empty(0)
        c0 = np.floor(t_a / self.period_s)
        c1 = np.floor(t_b / self.period_s)
        cycles = np.arange(c0, c1 + 1.0)
        times = (cycles[:, None] * self.period_s + self.seg_start_s[None, :]).ravel()
        return np.unique(times[(times > t_a) & (times < t_b)])


def dcm_from_angles(axes: tuple[str, ...], angles: ArrayLike) -> FloatArray:
    """``C_bs = R(axes[0], angles[:, 0]) @ R(axes[1], angles[:, 1])`` (outer to inner).

    Parameters
    ----------
    axes : tuple of {"x", "y", "z"}, length n_axes
    angles : array_like, shape (n, n_axes)
        Axis angles [rad].

    Returns
    -------
    ndarray, shape (n, 3, 3)
    """
    ang = np.atleast_2d(np.asarray(angles, dtype=float))
    C = rot_axis(axes[0], ang[:, 0])
    for i in range(1, len(axes)):
        C = C @ rot_axis(axes[i], ang[:, i])
    return C


def omega_bs_from_angles(axes: tuple[str, ...], angles: ArrayLike, rates: ArrayLike) -> FloatArray:
    """Table rate ``omega_bs_s`` [rad/s] from axis angles and rates.

    Parameters
    ----------
    axes : tuple of {"x", "y", "z"}, length n_axes
    angles : array_like, shape (n, n_axes)
        Axis angles [rad].
    rates : array_like, shape (n, n_axes)
        Axis rates [rad/s].

    Returns
    -------
    ndarray, shape (n, 3)
        Sum over axes of ``rate_i * (C_s,axis_i) a_i``: each axis rate is carried to S through
        the axes inside it.
    """
    ang = np.atleast_2d(np.asarray(angles, dtype=float))
    rat = np.atleast_2d(np.asarray(rates, dtype=float))
    n = ang.shape[0]
    out = np.zeros((n, 3))
    # One or two axes: the inner rate along the inner axis plus the outer rate rotated into S
    # by the inner rotation.
    if len(axes) == 1:
        out[:, AXIS_INDEX[axes[0]]] = rat[:, 0]
        return out
    e_o = np.zeros((n, 3))
    e_o[:, AXIS_INDEX[axes[0]]] = rat[:, 0]
    out = rotate_axis_vectors(axes[1], ang[:, 1], e_o, inverse=True)
    out[:, AXIS_INDEX[axes[1]]] += rat[:, 1]
    return out


def _uniform(scheme: str, axes: tuple[str, ...], start: list[float], rate: list[float]
             ) -> TurntableMotion:
    return TurntableMotion(
        scheme=scheme, axes=axes, start_rad=np.array(start), period_s=np.inf,
        advance_rad=np.zeros(len(axes)), seg_start_s=np.zeros(1),
        seg_rate_rps=np.array([rate], dtype=float), seg_angle_rad=np.zeros((1, len(axes))),
    )


def _piecewise(scheme: str, axes: tuple[str, ...], start: list[float],
               segments: list[tuple[float, list[float]]],
               accels: list[list[float]] | None = None) -> TurntableMotion:
    """Build a periodic profile from ``[(duration, [rate per axis]), ...]``.

    ``accels`` (one list per segment) makes the rates those at the segment starts, each axis
    accelerating at a constant rate inside its segment.
    """
    n_ax = len(axes)
    seg_start, seg_rate, seg_angle, seg_acc = [], [], [], []
    t = 0.0
    ang = np.zeros(n_ax)
    for i, (dur, rates) in enumerate(segments):
        if dur <= 0.0:
            continue
        seg_start.append(t)
        seg_rate.append(rates)
        seg_angle.append(ang.copy())
        t += dur
        ang = ang + np.asarray(rates, dtype=float) * dur
        if accels is not None:
            acc = np.asarray(accels[i], dtype=float)
            seg_acc.append(acc)
            ang = ang + 0.5 * acc * dur * dur
    return TurntableMotion(
        scheme=scheme, axes=axes, start_rad=np.array(start, dtype=float), period_s=t,
        advance_rad=ang, seg_start_s=np.array(seg_start), seg_rate_rps=np.array(seg_rate),
        seg_angle_rad=np.array(seg_angle),
        seg_accel_rps2=None if accels is None else np.array(seg_acc),
    )


def make_turntable(
    scheme: str, axis: str = "x", rate_dps: float = 0.0, start_angle_deg: float = 0.0,
    reverse_every_revs: float = 1.0, positions: int = 4, dwell_s: float = 10.0,
    inner_axis: str = "z", inner_rate_dps: float = 0.0, inner_start_angle_deg: float = 0.0,
    index_axes: int = 0, max_accel_dps2: float = 0.0,
) -> TurntableMotion:
    """Build the motion of a rotation scheme (see the module docstring).

    Parameters
    ----------
    scheme : {"none", "continuous", "reversing", "indexing", "two_axis"}
    axis : {"x", "y", "z"}
        Outer (or only) axis.
    rate_dps : float
        Rotation rate of the outer axis [deg/s], >= 0 (> 0 for reversing and indexing).
    start_angle_deg : float
        Outer angle at t = 0 [deg].
    reverse_every_revs : float
        Revolutions between reversals (``reversing``), > 0.
    positions : {2, 4, 8, 16}
        Indexing sequence (``indexing``).
    dwell_s : float
        Dwell at each position [s] (``indexing``), >= 0.
    inner_axis : {"x", "y", "z"}
        Inner axis (``two_axis`` and 8-position ``indexing``), different from ``axis``.
    inner_rate_dps : float
        Inner rate [deg/s] (``two_axis``).
    inner_start_angle_deg : float
        Inner angle at t = 0 [deg].
    index_axes : {0, 1, 2}
        Axes of the indexing sequence (:func:`index_sequence`; 1 with 8 positions = the
        single-axis eight-position sequence with reversal).
    max_accel_dps2 : float
        Largest table acceleration of an indexing move [deg/s^2]; 0 = rate steps (infinite
        acceleration), > 0 = trapezoidal moves (module docstring).

    Returns
    -------
    TurntableMotion

    Raises
    ------
    ValueError
        For an unknown scheme or axis, or parameters the scheme cannot use.
    """
    if scheme not in SCHEMES:
        raise ValueError(f"unknown turntable scheme {scheme!r}; allowed: {', '.join(SCHEMES)}")
    for name, ax in (("axis", axis), ("inner_axis", inner_axis)):
        if ax not in AXIS_INDEX:
            raise ValueError(f"unknown {name} {ax!r}; allowed: x, y, z")
    w = np.deg2rad(rate_dps)
    th0 = float(np.deg2rad(start_angle_deg))
    steps = index_sequence(positions, index_axes) if scheme == "indexing" else ()
    n_index_axes = 1 + max((a for a, _ in steps), default=0)
    two = scheme == "two_axis" or (scheme == "indexing" and n_index_axes == 2)
    if two and inner_axis == axis:
        raise ValueError(f"inner_axis must differ from axis ({axis!r}) for a two-axis motion")
    if scheme in ("reversing", "indexing") and not w > 0.0:
        raise ValueError(f"scheme {scheme!r} needs rate_dps > 0")
    if max_accel_dps2 < 0.0 or (max_accel_dps2 > 0.0 and scheme != "indexing"):
        raise ValueError("max_accel_dps2 must be >= 0 and applies to indexing moves only")
    if scheme == "none":
        return _uniform(scheme, (axis,), [th0], [0.0])
    if scheme == "continuous":
        return _uniform(scheme, (axis,), [th0], [w])
    if scheme == "two_axis":
        return _uniform(scheme, (axis, inner_axis), [th0, np.deg2rad(inner_start_angle_deg)],
                        [w, np.deg2rad(inner_rate_dps)])
    if scheme == "reversing":
        if not reverse_every_revs > 0.0:
            raise ValueError("reverse_every_revs must be > 0")
        half = 2.0 * np.pi * reverse_every_revs / w
        return _piecewise(scheme, (axis,), [th0], [(half, [w]), (half, [-w])])
    axes = (axis, inner_axis) if n_index_axes == 2 else (axis,)
    start = [th0, float(np.deg2rad(inner_start_angle_deg))][: len(axes)]
    segments: list[tuple[float, list[float]]] = []
    accels: list[list[float]] = []
    acc = float(np.deg2rad(max_accel_dps2))
    for ax_i, step_deg in steps:
        segments.append((dwell_s, [0.0] * len(axes)))
        accels.append([0.0] * len(axes))
        for dur, r0, a in move_profile(float(np.deg2rad(step_deg)), float(w), acc):
            rates = [0.0] * len(axes)
            rates[ax_i] = r0
            segments.append((dur, rates))
            acc_row = [0.0] * len(axes)
            acc_row[ax_i] = a
            accels.append(acc_row)
    return _piecewise(scheme, axes, start, segments, accels if acc > 0.0 else None)


def turntable_from_config(cfg: TurntableConfig) -> TurntableMotion:
    """Build the motion of the ``turntable`` section of a scenario."""
    return make_turntable(
        scheme=cfg.scheme, axis=cfg.axis, rate_dps=cfg.rate_dps,
        start_angle_deg=cfg.start_angle_deg, reverse_every_revs=cfg.reverse_every_revs,
        positions=cfg.positions, dwell_s=cfg.dwell_s, inner_axis=cfg.inner_axis,
        inner_rate_dps=cfg.inner_rate_dps, inner_start_angle_deg=cfg.inner_start_angle_deg,
        index_axes=cfg.index_axes, max_accel_dps2=cfg.max_accel_dps2,
    )


@dataclass(frozen=True, eq=False)
class EncoderModel:
    """Encoder of every table axis: quantization and latency.

    A reading stamped ``t`` reports the angles the table had at ``t - latency_s``, each rounded
    to the nearest multiple of ``resolution_rad`` (``0`` = ideal). Rates are the true axis
    rates at ``t - latency_s``, not quantized (a real table derives them by differencing or
    from the motor controller; they matter only for rate-based compensation).

    Attributes
    ----------
    motion : TurntableMotion
    resolution_rad : float
        Quantization step [rad], >= 0.
    latency_s : float
        Latency [s], >= 0.
    """

    motion: TurntableMotion
    resolution_rad: float = 0.0
    latency_s: float = 0.0

    def read(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Encoder readings stamped at ``t_s``.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Stamps as time since the scenario start [s].

        Returns
        -------
        angles_rad : ndarray, shape (n, n_axes)
            Unwrapped, quantized axis angles [rad].
        rates_rps : ndarray, shape (n, n_axes)
            Axis rates [rad/s].
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        if self.latency_s != 0.0:
            t = t - self.latency_s
        ang = self.motion.angles(t)
        if self.resolution_rad > 0.0:
            ang = quantize(ang, self.resolution_rad)
        return ang, self.motion.rates(t)


def quantize(angle_rad: ArrayLike, resolution_rad: float) -> FloatArray:
    """Round angles to the nearest multiple of ``resolution_rad`` (ties to even).

    Parameters
    ----------
    angle_rad : array_like
    resolution_rad : float
        Step [rad]; 0 returns the angles unchanged.

    Returns
    -------
    ndarray, same shape as ``angle_rad``
    """
    a = np.asarray(angle_rad, dtype=float)
    if resolution_rad <= 0.0:
        return a.copy()
    return np.round(a / resolution_rad) * resolution_rad
