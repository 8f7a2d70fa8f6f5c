"""Strapdown mechanization in the local-level NED frame N, for a CINS and a RINS.

What is integrated
------------------
The state is the attitude of the IMU *sensor* frame, ``C_ns``, the velocity ``v_n`` (NED,
relative to the Earth) and the WGS-84 position ``lat, lon, h``. The body attitude is an
output, ``C_nb = C_ns @ C_sb(encoder)``, with the encoder angles at the IMU stamp. Because
the same encoder reading closes one interval and opens the next, this is the same as applying
the paper's ``T^BS`` at both ends of every interval (docs/architecture.md)::

    C_nb,k = C_nn,k  C_nb,k-1  T^BS_k-1  dC^S_k  T^SB_k        (eqs. (3)-(4) done exactly)

with ``dC^S_k`` the sensor-frame attitude increment over ``(t_k-1, t_k]`` and ``C_nn,k`` the
rotation of N over the interval. A CINS is the special case ``C_bs = I`` (no table axes).

Per interval ``h = t_k - t_k-1`` (Groves, 2nd ed., ch. 5; Savage 1998):

* **Attitude**: rotation vector ``phi = a_k + (1/12) a_k-1 x a_k`` (two-sample coning
  correction, with the previous increment), ``exp(phi)`` by Rodrigues' formula; the N-frame
  rotation ``C_nn = exp(-[omega_in_n h x])`` with the Earth rate and the transport rate at
  the middle of the interval; re-orthonormalization every step.
* **Velocity**: the specific-force increment with rotation compensation
  ``J_l(a) dv = dv + 1/2 a x dv + 1/6 a x (a x dv) + ...`` (exact for a constant rate and
  force) plus the sculling correction ``(1/12)(a_k-1 x dv_k + dv_k-1 x a_k)``, carried to
  N with ``C_nb,k-1`` and the N-frame rotation compensation ``J_l(omega_in_n h)^-1``
  (``I - 1/2 [omega_in h x] + ...``); normal gravity (Somigliana, :mod:`rins_sim.world.earth`),
  Coriolis and transport terms at the middle of the interval (one predictor-corrector pass).
* **Position**: trapezoidal integration of ``dlat/dt, dlon/dt, dh/dt`` from the old and new
  velocities, with the radii of curvature at both ends.

Vertical channel
----------------
``vertical_channel="free"`` integrates the height as above (unstable: time constant
``1 / sqrt(-d(gamma)/dh)``, about 9.5 min). ``"fixed"`` sets the down velocity to 0 and the
height to ``fixed_height_m`` in both passes of every step. ``"aided"`` adds an acceleration
correction to the down velocity at every step and, at each stamp that carries a height
measurement, corrects height, down velocity and that correction with the gains
``(k1, k2, k3)`` of a third-order loop (:func:`vertical_loop_gains`,
docs/long-endurance.md).

Table-aided increments (RINS)
-----------------------------
The coning and sculling algorithms assume that the sensor increments of neighbouring
intervals describe a slowly varying rate. On a turntable spinning at 360 deg/s and sampled at
200 Hz the sensor frame turns 1.8 deg per sample, and the textbook algorithms applied to the
raw sensor increments leave systematic errors (about 2e-4 of ``g`` in the specific-force
direction and a few 1e-7 rad/h of attitude drift; ``table_aided=False`` reproduces them).
The navigator therefore splits the gyro input the way the sensor physics does,
``omega_is_s = C_sb omega_ib_b + omega_bs_s``: the table motion inside the interval is
rebuilt from the encoder angles and rates at both ends (each axis at a constant rate, or a
single rate step located from the two end rates, which is exact for the piecewise
constant-rate schemes of :mod:`rins_sim.world.turntable`), the body rate and body specific force
are taken constant over the interval, and the sensor increments are solved for them::

    dtheta_s = [integral C_sb dt] omega_ib_b + integral omega_bs_s dt
    dv_s     = [integral C_sb dt] f_b

(integrals by 3-point Gauss-Legendre on each constant-rate piece, exact to rounding). The
coning and sculling corrections are then applied to these body-frame increments, whose
rotation is slow, and ``dC^S = T^SB_k-1 exp(phi_b) T^BS_k``. To first order the total
rotation still comes from the gyros only: an encoder error about the table axis moves
rotation between ``exp(phi_b)`` and ``T^BS`` without changing ``dC^S``, so encoder
quantization and latency reach ``C_ns`` only at second order. With ``C_bs = I`` the
procedure reduces exactly to the textbook algorithms. A trapezoidal table move
(``turntable.max_accel_dps2``) is not piecewise constant in rate: on a ramp the located step
falls at mid-interval, the sensor angle is off by ``alpha h^2 / 24`` on average, and the
velocity error stays below ``g Omega h^2 / 24`` per ramp (1.6e-6 m/s at 9 deg/s and 200 Hz;
docs/long-endurance.md, section 3).

Inputs
------
IMU samples stamped ``t_k`` are either increments over ``(t_k-1, t_k]`` or mean rates over
the interval (``increment = rate * h``, exact), or instantaneous rates at the stamps
(``Navigator(samples="instantaneous")``): these are carried to the body frame at their stamps
with the encoder reading there and integrated with the trapezoidal rule, an approximation of
order ``h^2`` times the body-rate curvature (passing them as means, ``rate * h``, would lag a
turning sensor frame by half an interval). Stamps should be seconds since the scenario start
so that ``h`` keeps full precision. The turntable is described by its axes (outer to inner,
unit vectors; the innermost carries S) and, per IMU stamp, the encoder angles (any
unwrapping: each step takes the ``2 pi`` branch closest to the rate-predicted increment) and
optionally the axis rates.
:func:`interpolate_encoder` brings encoder readings at their own stamps to the IMU stamps.

Speed and chunk invariance
--------------------------
The loop over samples is a numba ``@njit(cache=True)`` kernel: a Python loop over the same
per-sample work runs about 50 times slower (tens of microseconds per sample against well under
one). All the state a step needs (``C_ns``, ``v_n``, position, the previous increments, the
previous encoder reading, the sample count) lives in the :class:`Navigator`, and every
operation is scalar and done in a fixed order, so feeding samples one at a time, in batches,
or all at once gives bit-identical results.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from rins_sim.world import earth
from rins_sim.world.earth import EarthModel
from rins_sim.world.frames import AXIS_INDEX, axis_unit, rotvec_to_dcm

FloatArray = NDArray[np.float64]

# ---------------------------------------------------------------------------------------------
# constants of the kernels

_A = earth.WGS84_A_M
_E2 = earth.WGS84_E2
_F = earth.WGS84_F
_B = earth.WGS84_B_M
_GE = earth.GAMMA_EQUATOR_MPS2
_K_SOM = (earth.WGS84_B_M * earth.GAMMA_POLE_MPS2) / (_A * earth.GAMMA_EQUATOR_MPS2) - 1.0
_M_GRAV = earth.WGS84_OMEGA_IE_RPS**2 * earth.WGS84_A_M**2 * earth.WGS84_B_M / earth.WGS84_GM_M3PS2
_TWO_PI = 2.0 * math.pi

_GL_X = np.array([0.5 - math.sqrt(15.0) / 10.0, 0.5, 0.5 + math.sqrt(15.0) / 10.0])
"""3-point Gauss-Legendre nodes on [0, 1]."""
_GL_W = np.array([5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0])
"""Their weights (sum 1)."""

# state vector layout (float64)
_S_T = 0  # stamp of the last sample
_S_C = 1  # C_ns, 9 values row-major
_S_V = 10  # v_n
_S_LAT, _S_LON, _S_H = 13, 14, 15
_S_A = 16  # previous attitude increment (body axes; sensor axes without table aiding)
_S_DV = 19  # previous velocity increment
_S_ANG = 22  # previous encoder angles (up to MAX_AXES)
_S_RATE = 24  # previous encoder rates
_S_WB = 28  # previous instantaneous body rate (instantaneous samples)
_S_FB = 31  # previous instantaneous body specific force
_S_AC = 34  # vertical channel (aided): acceleration correction state [m/s^2], down positive
_S_TM = 35  # vertical channel (aided): stamp of the last height measurement [s]
_STATE_LEN = 36

MAX_AXES = 2
"""Largest number of turntable axes."""

# flags
_F_CONING, _F_SCULLING, _F_AIDED, _F_RATES_IN, _F_HAS_RATES, _F_INSTANT = 0, 1, 2, 3, 4, 5
_F_VERT = 6  # vertical channel: index in VERTICAL_CHANNELS
_F_TABLE = 7  # table demodulation: _T_COMPUTE, _T_STORE (compute and keep) or _T_REUSE
_N_FLAGS = 8
_T_COMPUTE, _T_STORE, _T_REUSE = 0, 1, 2
# a row of the kept table demodulation of a sample: A^-1 (9, row-major), the table's
# rotation increment (3), C_bs at the sample (9, row-major)
_D_AINV, _D_WTAB, _D_CBS = 0, 9, 12
_N_D = 21

VERTICAL_CHANNELS: tuple[str, ...] = ("free", "fixed", "aided")
"""Vertical channel of the navigator (see :class:`Navigator`, docs/vertical-channel.md)."""
_V_FREE, _V_FIXED, _V_AIDED = 0, 1, 2
# vertical parameters vector: k1 [1/s], k2 [1/s^2], k3 [1/s^3], fixed height [m]
_VP_K1, _VP_K2, _VP_K3, _VP_H = 0, 1, 2, 3
_N_VP = 4

SAMPLE_KINDS: tuple[str, ...] = ("mean", "instantaneous")
"""What a rate sample is: the mean over its interval, or the value at its stamp."""


# ---------------------------------------------------------------------------------------------
# scalar helpers (compiled)


@njit(cache=True)
def _radii(lat: float) -> tuple[float, float]:  # pragma: no cover - compiled
    return _radii_s(math.sin(lat))


@njit(cache=True)
def _radii_s(s: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """Meridian and normal radii ``(R_N, R_E)`` [m] from ``s = sin(lat)``."""
    den = 1.0 - _E2 * s * s
    r_e = _A / math.sqrt(den)
    r_n = _A * (1.0 - _E2) / (den * math.sqrt(den))
    return r_n, r_e


@njit(cache=True)
def _gravity(lat: float, h: float) -> float:  # pragma: no cover - compiled
    return _gravity_s(math.sin(lat), h)


@njit(cache=True)
def _gravity_s(s: float, h: float) -> float:  # pragma: no cover - compiled
    """Normal gravity [m/s^2] from ``s = sin(lat)`` and the height ``h`` [m]."""
    s2 = s * s
    g0 = _GE * (1.0 + _K_SOM * s2) / math.sqrt(1.0 - _E2 * s2)
    return g0 * (1.0 - 2.0 / _A * (1.0 + _F + _M_GRAV - 2.0 * _F * s2) * h
                 + 3.0 / (_A * _A) * h * h)


@njit(cache=True)
def _rot_axis(n: FloatArray, ang: float, out: FloatArray) -> None:  # pragma: no cover
    """``out = R(n, ang)`` (right-handed rotation about the unit vector ``n``)."""
    c = math.cos(ang)
    s = math.sin(ang)
    v = 1.0 - c
    x, y, z = n[0], n[1], n[2]
    out[0, 0] = c + v * x * x
    out[0, 1] = v * x * y - s * z
    out[0, 2] = v * x * z + s * y
    out[1, 0] = v * y * x + s * z
    out[1, 1] = c + v * y * y
    out[1, 2] = v * y * z - s * x
    out[2, 0] = v * z * x - s * y
    out[2, 1] = v * z * y + s * x
    out[2, 2] = c + v * z * z


@njit(cache=True)
def _mm(a: FloatArray, b: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _mmt(a: FloatArray, b: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = a @ b.T``."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@njit(cache=True)
def _mtm(a: FloatArray, b: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = a.T @ b``."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[0, i] * b[0, j] + a[1, i] * b[1, j] + a[2, i] * b[2, j]


@njit(cache=True)
def _mv(a: FloatArray, v: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]


@njit(cache=True)
def _mtv(a: FloatArray, v: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = a.T @ v``."""
    for i in range(3):
        out[i] = a[0, i] * v[0] + a[1, i] * v[1] + a[2, i] * v[2]


@njit(cache=True)
def _cross(a: FloatArray, b: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    x = a[1] * b[2] - a[2] * b[1]
    y = a[2] * b[0] - a[0] * b[2]
    z = a[0] * b[1] - a[1] * b[0]
    out[0] = x
    out[1] = y
    out[2] = z


@njit(cache=True)
def _expm(phi: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """Rodrigues: ``out = exp([phi x])``."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if th2 < 1e-8:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    x, y, z = phi[0], phi[1], phi[2]
    out[0, 0] = 1.0 - b * (y * y + z * z)
    out[0, 1] = b * x * y - a * z
    out[0, 2] = b * x * z + a * y
    out[1, 0] = b * x * y + a * z
    out[1, 1] = 1.0 - b * (x * x + z * z)
    out[1, 2] = b * y * z - a * x
    out[2, 0] = b * x * z - a * y
    out[2, 1] = b * y * z + a * x
    out[2, 2] = 1.0 - b * (x * x + y * y)


@njit(cache=True)
def _jl_apply(phi: FloatArray, v: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = J_l(phi) v = v + A phi x v + B phi x (phi x v)`` (left Jacobian of SO(3))."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if th2 < 1e-6:
        a = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
        b = 1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0
    else:
        th = math.sqrt(th2)
        a = (1.0 - math.cos(th)) / th2
        b = (th - math.sin(th)) / (th2 * th)
    c1x = phi[1] * v[2] - phi[2] * v[1]
    c1y = phi[2] * v[0] - phi[0] * v[2]
    c1z = phi[0] * v[1] - phi[1] * v[0]
    c2x = phi[1] * c1z - phi[2] * c1y
    c2y = phi[2] * c1x - phi[0] * c1z
    c2z = phi[0] * c1y - phi[1] * c1x
    out[0] = v[0] + a * c1x + b * c2x
    out[1] = v[1] + a * c1y + b * c2y
    out[2] = v[2] + a * c1z + b * c2z


@njit(cache=True)
def _jl_inv_apply(phi: FloatArray, v: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = J_l(phi)^-1 v = v - 1/2 phi x v + C phi x (phi x v)``."""
    th2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if th2 < 1e-6:
        c = 1.0 / 12.0 + th2 / 720.0 + th2 * th2 / 30240.0
    else:
        th = math.sqrt(th2)
        c = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    c1x = phi[1] * v[2] - phi[2] * v[1]
    c1y = phi[2] * v[0] - phi[0] * v[2]
    c1z = phi[0] * v[1] - phi[1] * v[0]
    c2x = phi[1] * c1z - phi[2] * c1y
    c2y = phi[2] * c1x - phi[0] * c1z
    c2z = phi[0] * c1y - phi[1] * c1x
    out[0] = v[0] - 0.5 * c1x + c * c2x
    out[1] = v[1] - 0.5 * c1y + c * c2y
    out[2] = v[2] - 0.5 * c1z + c * c2z


@njit(cache=True)
def _inv3(a: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    c00 = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c01 = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c02 = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    det = a[0, 0] * c00 + a[0, 1] * c01 + a[0, 2] * c02
    r = 1.0 / det
    out[0, 0] = c00 * r
    out[1, 0] = c01 * r
    out[2, 0] = c02 * r
    out[0, 1] = (a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]) * r
    out[1, 1] = (a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]) * r
    out[2, 1] = (a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]) * r
    out[0, 2] = (a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]) * r
    out[1, 2] = (a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]) * r
    out[2, 2] = (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]) * r


@njit(cache=True)
def _orthonormalize(c: FloatArray, tmp: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = c - 1/2 (c c^T - I) c`` (first-order re-orthonormalization)."""
    _mmt(c, c, tmp)
    for i in range(3):
        tmp[i, i] -= 1.0
    for i in range(3):
        for j in range(3):
            out[i, j] = c[i, j] - 0.5 * (tmp[i, 0] * c[0, j] + tmp[i, 1] * c[1, j]
                                         + tmp[i, 2] * c[2, j])


@njit(cache=True)
def _table_dcm(axes: FloatArray, naxes: int, ang: FloatArray, tmp: FloatArray,
               tmp2: FloatArray, out: FloatArray) -> None:  # pragma: no cover
    """``out = C_bs = R(axes[0], ang[0]) @ R(axes[1], ang[1])``."""
    if naxes == 0:
        for i in range(3):
            for j in range(3):
                out[i, j] = 1.0 if i == j else 0.0
        return
    _rot_axis(axes[0], ang[0], out)
    for m in range(1, naxes):
        _rot_axis(axes[m], ang[m], tmp)
        _mm(out, tmp, tmp2)
        out[:, :] = tmp2


# ---------------------------------------------------------------------------------------------
# the kernel


@njit(cache=True)
def _table_rate_s(axes: FloatArray, naxes: int, ang: FloatArray, rate: FloatArray,
                  tmp: FloatArray, e_o: FloatArray, r1: FloatArray,
                  out: FloatArray) -> None:  # pragma: no cover - compiled
    """Table rate ``omega_bs_s`` (3,) from axis angles and rates, outer to inner.

    ``omega_bs_s = sum_m R_inner(m)^T ... (rate_m a_m)``: each axis rate carried through the
    rotations of the axes inside it.
    """
    for i in range(3):
        out[i] = 0.0
    for m in range(naxes):
        for i in range(3):
            e_o[i] = axes[m, i] * rate[m]
        for mm in range(m + 1, naxes):
            _rot_axis(axes[mm], ang[mm], tmp)
            _mtv(tmp, e_o, r1)
            for i in range(3):
                e_o[i] = r1[i]
        for i in range(3):
            out[i] += e_o[i]


@njit(cache=True)
def _same_bits(a: float, b: float) -> bool:  # pragma: no cover - compiled
    """``a`` and ``b`` are the same float, sign of zero included (no NaN here)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@njit(cache=True, nogil=True)
def _navigate(t: FloatArray, x_w: FloatArray, x_f: FloatArray, ang_in: FloatArray,
              rate_in: FloatArray, axes: FloatArray, naxes: int, flags: NDArray[np.int64],
              omega_ie: float, st: FloatArray, count: NDArray[np.int64],
              out_cns: FloatArray, out_cnb: FloatArray, out_v: FloatArray,
              out_pos: FloatArray, vpar: FloatArray,
              h_meas: FloatArray, dem: FloatArray,
              rows: NDArray[np.int64]) -> None:  # pragma: no cover - compiled
    n = t.shape[0]
    n_rows = rows.shape[0]
    r = 0  # the next output row: the solution is written at the samples ``rows`` only
    vert = flags[_F_VERT]
    coning = flags[_F_CONING] != 0
    sculling = flags[_F_SCULLING] != 0
    aided = flags[_F_AIDED] != 0
    rates_in = flags[_F_RATES_IN] != 0
    has_rates = flags[_F_HAS_RATES] != 0
    instant = flags[_F_INSTANT] != 0 and rates_in
    # the table's part of the increments, kept from a run with the same table (TableMemo):
    # computed and stored (first run), or read back (the next ones); mean samples only
    tab = flags[_F_TABLE] if (naxes > 0 and aided and not instant) else _T_COMPUTE
    reuse = tab == _T_REUSE
    wb_k = np.empty(3)
    fb_k = np.empty(3)

    cns = np.empty((3, 3))
    cbs0 = np.empty((3, 3))
    cbs1 = np.empty((3, 3))
    ctau = np.empty((3, 3))
    amat = np.empty((3, 3))
    ainv = np.empty((3, 3))
    m1 = np.empty((3, 3))
    m2 = np.empty((3, 3))
    m3 = np.empty((3, 3))
    tmp = np.empty((3, 3))
    tmp2 = np.empty((3, 3))
    rot = np.empty((3, 3))
    dth = np.empty(3)
    dvs = np.empty(3)
    wbs = np.empty(3)
    wtab = np.empty(3)
    e_o = np.empty(3)
    r1 = np.empty(3)
    a_k = np.empty(3)
    dvb = np.empty(3)
    phi = np.empty(3)
    dvr = np.empty(3)
    c1 = np.empty(3)
    c2 = np.empty(3)
    fn = np.empty(3)
    dvn = np.empty(3)
    win = np.empty(3)
    wcor = np.empty(3)
    v0 = np.empty(3)
    v1 = np.empty(3)
    vm = np.empty(3)
    a_prev = np.empty(3)
    dv_prev = np.empty(3)
    ang0 = np.zeros(MAX_AXES)
    ang1 = np.zeros(MAX_AXES)
    angt = np.zeros(MAX_AXES)
    r_a = np.zeros(MAX_AXES)  # rate before the step
    r_b = np.zeros(MAX_AXES)  # rate after the step
    rsel = np.zeros(MAX_AXES)  # the rate of each axis at one instant
    t_step = np.zeros(MAX_AXES)
    edges = np.zeros(MAX_AXES + 2)
    prev_ang = np.zeros(MAX_AXES)  # table angles and rates of the last ctau and wbs
    prev_rsel = np.zeros(MAX_AXES)
    have_prev = False

    for i in range(3):
        for j in range(3):
            cns[i, j] = st[_S_C + 3 * i + j]

    for k in range(n):
        tp = st[_S_T]
        tk = t[k]
        h = tk - tp
        first = count[0] == 0
        for i in range(3):
            if rates_in:
                dth[i] = x_w[k, i] * h
                dvs[i] = x_f[k, i] * h
            else:
                dth[i] = x_w[k, i]
                dvs[i] = x_f[k, i]
            a_prev[i] = st[_S_A + i]
            dv_prev[i] = st[_S_DV + i]

        # ---- table at both ends of the interval and its motion inside -------------------
        for m in range(naxes):
            ang0[m] = st[_S_ANG + m]
            ang1[m] = ang_in[k, m]
            d = ang1[m] - ang0[m]
            if has_rates:
                ra = st[_S_RATE + m]
                rb = rate_in[k, m]
                expect = 0.5 * (ra + rb) * h
            else:
                ra = 0.0
                rb = 0.0
                expect = 0.0
            if reuse:
                continue
            d += _TWO_PI * math.floor((expect - d) / _TWO_PI + 0.5)
            # piecewise constant rate: one step located from the end rates, if consistent
            t_step[m] = h
            r_a[m] = d / h
            r_b[m] = d / h
            if has_rates and ra != rb:
                ts = (d - rb * h) / (ra - rb)
                if ts > 0.0 and ts < h:
                    t_step[m] = ts
                    r_a[m] = ra
                    r_b[m] = (d - ra * ts) / (h - ts)
        # C_bs at both ends; the start is the last step's end (same angles, same bits), and
        # a table at rest has the same at both ends
        if k > 0:
            for i in range(3):
                for j in range(3):
                    cbs0[i, j] = cbs1[i, j]
        else:
            _table_dcm(axes, naxes, ang0, tmp, tmp2, cbs0)
        rest = True
        for m in range(naxes):
            if not _same_bits(ang1[m], ang0[m]):
                rest = False
        if reuse:
            for i in range(3):
                for j in range(3):
                    cbs1[i, j] = dem[k, _D_CBS + 3 * i + j]
        elif not rest:
            _table_dcm(axes, naxes, ang1, tmp, tmp2, cbs1)
        elif k == 0:
            for i in range(3):
                for j in range(3):
                    cbs1[i, j] = cbs0[i, j]

        # ---- body-frame increments -----------------------------------------------------
        if instant:
            # Samples at the stamps: demodulate them there (exactly), then integrate the slow
            # body-frame values with the trapezoidal rule (rectangular for the first one).
            if naxes > 0 and aided:
                for m in range(naxes):
                    rsel[m] = rate_in[k, m] if has_rates else r_b[m]
                _table_rate_s(axes, naxes, ang1, rsel, tmp, e_o, r1, wbs)
                for i in range(3):
                    c1[i] = x_w[k, i] - wbs[i]
                _mv(cbs1, c1, wb_k)
                for i in range(3):
                    c1[i] = x_f[k, i]
                _mv(cbs1, c1, fb_k)
            else:
                for i in range(3):
                    wb_k[i] = x_w[k, i]
                    fb_k[i] = x_f[k, i]
            for i in range(3):
                if first:
                    a_k[i] = wb_k[i] * h
                    dvb[i] = fb_k[i] * h
                else:
                    a_k[i] = 0.5 * (st[_S_WB + i] + wb_k[i]) * h
                    dvb[i] = 0.5 * (st[_S_FB + i] + fb_k[i]) * h
                st[_S_WB + i] = wb_k[i]
                st[_S_FB + i] = fb_k[i]
        elif naxes == 0 or not aided:
            for i in range(3):
                a_k[i] = dth[i]
                dvb[i] = dvs[i]
        elif reuse:
            for i in range(3):
                c1[i] = dth[i] - dem[k, _D_WTAB + i]
                for j in range(3):
                    ainv[i, j] = dem[k, _D_AINV + 3 * i + j]
            _mv(ainv, c1, a_k)
            _mv(ainv, dvs, dvb)
            for i in range(3):
                a_k[i] *= h
                dvb[i] *= h
        else:
            # sub-interval edges at the rate steps (sorted)
            ne = 1
            edges[0] = 0.0
            for m in range(naxes):
                if t_step[m] < h:
                    pos = ne
                    while pos > 1 and edges[pos - 1] > t_step[m]:
                        edges[pos] = edges[pos - 1]
                        pos -= 1
                    edges[pos] = t_step[m]
                    ne += 1
            edges[ne] = h
            for i in range(3):
                wtab[i] = 0.0
                for j in range(3):
                    amat[i, j] = 0.0
            if naxes == 1:
                # one axis n: C_sb = c I + (1 - c) n n^T - s [n x], table increment d n
                sw = 0.0
                sc = 0.0
                ss = 0.0
                for p in range(ne):
                    ta = edges[p]
                    ln = edges[p + 1] - ta
                    if not ln > 0.0:
                        continue
                    for q in range(3):
                        tau = ta + ln * _GL_X[q]
                        w = ln * _GL_W[q]
                        if tau <= t_step[0]:
                            at = ang0[0] + r_a[0] * tau
                        else:
                            at = ang0[0] + r_a[0] * t_step[0] + r_b[0] * (tau - t_step[0])
                        sw += w
                        sc += w * math.cos(at)
                        ss += w * math.sin(at)
                nx, ny, nz = axes[0, 0], axes[0, 1], axes[0, 2]
                v = sw - sc
                amat[0, 0] = sc + v * nx * nx
                amat[0, 1] = v * nx * ny + ss * nz
                amat[0, 2] = v * nx * nz - ss * ny
                amat[1, 0] = v * ny * nx - ss * nz
                amat[1, 1] = sc + v * ny * ny
                amat[1, 2] = v * ny * nz + ss * nx
                amat[2, 0] = v * nz * nx + ss * ny
                amat[2, 1] = v * nz * ny - ss * nx
                amat[2, 2] = sc + v * nz * nz
                dtab = r_a[0] * t_step[0] + r_b[0] * (h - t_step[0])
                for i in range(3):
                    wtab[i] = dtab * axes[0, i]
                ne = 0  # done: skip the general loop
            for p in range(ne):
                ta = edges[p]
                tb = edges[p + 1]
                ln = tb - ta
                if not ln > 0.0:
                    continue
                for q in range(3):
                    tau = ta + ln * _GL_X[q]
                    w = ln * _GL_W[q]
                    for m in range(naxes):
                        if tau <= t_step[m]:
                            angt[m] = ang0[m] + r_a[m] * tau
                        else:
                            angt[m] = ang0[m] + r_a[m] * t_step[m] + r_b[m] * (tau - t_step[m])
                    for m in range(naxes):
                        rsel[m] = r_a[m] if tau <= t_step[m] else r_b[m]
                    # a table at rest (or any repeated angles and rates) gives the same
                    # C_bs and table rate: reuse the last ones (same inputs, same bits)
                    same = have_prev
                    for m in range(naxes):
                        if not (_same_bits(angt[m], prev_ang[m])
                                and _same_bits(rsel[m], prev_rsel[m])):
                            same = False
                    if not same:
                        _table_dcm(axes, naxes, angt, tmp, tmp2, ctau)
                        # omega_bs_s = rate_inner a_inner + rate_outer R_inner^T a_outer
                        _table_rate_s(axes, naxes, angt, rsel, tmp, e_o, r1, wbs)
                        for m in range(naxes):
                            prev_ang[m] = angt[m]
                            prev_rsel[m] = rsel[m]
                        have_prev = True
                    for i in range(3):
                        wtab[i] += w * wbs[i]
                        for j in range(3):
                            amat[i, j] += w * ctau[j, i]  # C_sb = C_bs^T
            _inv3(amat, ainv)
            if tab == _T_STORE:
                for i in range(3):
                    dem[k, _D_WTAB + i] = wtab[i]
                    for j in range(3):
                        dem[k, _D_AINV + 3 * i + j] = ainv[i, j]
                        dem[k, _D_CBS + 3 * i + j] = cbs1[i, j]
            for i in range(3):
                c1[i] = dth[i] - wtab[i]
            _mv(ainv, c1, a_k)
            _mv(ainv, dvs, dvb)
            for i in range(3):
                a_k[i] *= h
                dvb[i] *= h

        # ---- coning, rotation and sculling ---------------------------------------------
        for i in range(3):
            phi[i] = a_k[i]
        if coning and not first:
            _cross(a_prev, a_k, c1)
            for i in range(3):
                phi[i] += c1[i] / 12.0
        if sculling:
            if aided or naxes == 0:
                _jl_apply(a_k, dvb, dvr)
            else:
                _cross(a_k, dvb, c1)
                for i in range(3):
                    dvr[i] = dvb[i] + 0.5 * c1[i]
            if not first:
                _cross(a_prev, dvb, c1)
                _cross(dv_prev, a_k, c2)
                for i in range(3):
                    dvr[i] += (c1[i] + c2[i]) / 12.0
        else:
            for i in range(3):
                dvr[i] = dvb[i]

        # ---- specific force to N with C_nb,k-1 (or C_ns,k-1 without table aiding) ------
        if aided:
            _mmt(cns, cbs0, m1)  # C_nb,k-1 = C_ns C_bs0^T
            _mv(m1, dvr, fn)
        else:
            _mv(cns, dvr, fn)

        # ---- velocity and position: predictor, then corrector at mid-interval ------------
        lat0 = st[_S_LAT]
        lon0 = st[_S_LON]
        h0 = st[_S_H]
        for i in range(3):
            v0[i] = st[_S_V + i]
        # sin and cos of each latitude once: the radii, the Earth rate and gravity share them
        sl0 = math.sin(lat0)
        cl0 = math.cos(lat0)
        rn0, re0 = _radii_s(sl0)
        lat1 = lat0
        lon1 = lon0
        h1 = h0
        rn1 = rn0
        re1 = re0
        cl1 = cl0
        for it in range(2):
            if it == 0:  # predictor: everything at the start of the interval
                hm = h0
                for i in range(3):
                    vm[i] = v0[i]
                rnm = rn0
                rem = re0
                sl = sl0
                cl = cl0
            else:  # corrector: at the middle, from the predicted end
                latm = 0.5 * (lat0 + lat1)
                hm = 0.5 * (h0 + h1)
                for i in range(3):
                    vm[i] = 0.5 * (v0[i] + v1[i])
                sl = math.sin(latm)
                cl = math.cos(latm)
                rnm, rem = _radii_s(sl)
            wie_n = omega_ie * cl
            wie_d = -omega_ie * sl
            wen_n = vm[1] / (rem + hm)
            wen_e = -vm[0] / (rnm + hm)
            wen_d = -vm[1] * (sl / cl) / (rem + hm)
            win[0] = (wie_n + wen_n) * h
            win[1] = wen_e * h
            win[2] = (wie_d + wen_d) * h
            _jl_inv_apply(win, fn, dvn)
            wcor[0] = 2.0 * wie_n + wen_n
            wcor[1] = wen_e
            wcor[2] = 2.0 * wie_d + wen_d
            _cross(wcor, vm, c1)
            g = _gravity_s(sl, hm)
            v1[0] = v0[0] + dvn[0] - c1[0] * h
            v1[1] = v0[1] + dvn[1] - c1[1] * h
            v1[2] = v0[2] + dvn[2] + (g - c1[2]) * h
            if vert == _V_AIDED:
                v1[2] += st[_S_AC] * h
            elif vert == _V_FIXED:
                v1[2] = 0.0
            # trapezoidal position (radii at the latest estimate of the end point)
            if it == 1:
                rn1, re1 = _radii(lat1)
                cl1 = math.cos(lat1)
            h1 = h0 - 0.5 * (v0[2] + v1[2]) * h
            if vert == _V_FIXED:
                h1 = vpar[_VP_H]
            lat1 = lat0 + 0.5 * h * (v0[0] / (rn0 + h0) + v1[0] / (rn1 + h1))
            lon1 = lon0 + 0.5 * h * (v0[1] / ((re0 + h0) * cl0) + v1[1] / ((re1 + h1) * cl1))

        # ---- vertical channel aided by a height measurement at this stamp -------------------
        # Third-order loop, corrections applied as impulses over the time since the last
        # measurement: h -= k1 e dt, v_d += k2 e dt, a_c += k3 e dt (e = h - h_measured).
        if vert == _V_AIDED and not math.isnan(h_meas[k]):
            e_h = h1 - h_meas[k]
            dtm = tk - st[_S_TM]
            h1 -= vpar[_VP_K1] * e_h * dtm
            v1[2] += vpar[_VP_K2] * e_h * dtm
            st[_S_AC] += vpar[_VP_K3] * e_h * dtm
            st[_S_TM] = tk

        # ---- attitude: C_ns,k = C_nn C_ns,k-1 dC^S, N-frame rate of the corrector --------
        for i in range(3):
            win[i] = -win[i]
        _expm(win, rot)  # C_nn = exp(-[omega_in h x])
        _expm(phi, m2)
        if aided and naxes > 0:
            _mtm(cbs0, m2, m3)  # C_sb0 exp(phi_b)
            _mm(m3, cbs1, m2)  # dC^S
        _mm(cns, m2, m3)
        _mm(rot, m3, m1)
        _orthonormalize(m1, tmp, cns)

        # ---- store ---------------------------------------------------------------------
        st[_S_T] = tk
        for i in range(3):
            for j in range(3):
                st[_S_C + 3 * i + j] = cns[i, j]
            st[_S_V + i] = v1[i]
            st[_S_A + i] = a_k[i]
            st[_S_DV + i] = dvb[i]
        st[_S_LAT] = lat1
        st[_S_LON] = lon1
        st[_S_H] = h1
        if r < n_rows and rows[r] == k:
            _mmt(cns, cbs1, m1)  # C_nb = C_ns C_sb
            for i in range(3):
                for j in range(3):
                    out_cns[r, i, j] = cns[i, j]
                    out_cnb[r, i, j] = m1[i, j]
                out_v[r, i] = v1[i]
            out_pos[r, 0] = lat1
            out_pos[r, 1] = lon1
            out_pos[r, 2] = h1
            r += 1
        for m in range(naxes):
            st[_S_ANG + m] = ang1[m]
            st[_S_RATE + m] = rate_in[k, m] if has_rates else 0.0
        count[0] += 1


# ---------------------------------------------------------------------------------------------
# public API


def table_axes(axes: Sequence[str] | ArrayLike) -> FloatArray:
    """Unit vectors of turntable axes, outer to inner.

    Parameters
    ----------
    axes : sequence of {"x", "y", "z"} or array_like, shape (m, 3)
        Axis names (sensor axes, as in :mod:`rins_sim.world.turntable`) or unit vectors (the outer
        axis in B, the inner one in the outer gimbal frame). ``()`` for no table (CINS).

    Returns
    -------
    ndarray, shape (m, 3)

    Raises
    ------
    ValueError
        For more than :data:`MAX_AXES` axes, unknown names or vectors that are not unit.
    """
    items = list(axes) if not isinstance(axes, np.ndarray) else list(axes)
    if len(items) > MAX_AXES:
        raise ValueError(f"at most {MAX_AXES} table axes are supported, got {len(items)}")
    out = np.zeros((len(items), 3))
    for i, a in enumerate(items):
        if isinstance(a, str):
            if a not in AXIS_INDEX:
                raise ValueError(f"unknown table axis {a!r}; allowed: x, y, z")
            out[i] = axis_unit(a)
        else:
            v = np.asarray(a, dtype=float).reshape(3)
            if abs(np.linalg.norm(v) - 1.0) > 1e-9:
                raise ValueError(f"table axis {v.tolist()} is not a unit vector")
            out[i] = v
    return out


def vertical_loop_gains(time_constant_s: float, lat_rad: float = 0.0,
                        h_m: float = 0.0) -> tuple[float, float, float]:
    """Gains of the third-order height-aided vertical loop, three poles at ``-1/tau``.

    Height error ``dh`` (up), vertical velocity error ``dv`` (up) and the acceleration
    correction ``a_c`` obey, with ``e = dh`` minus the measurement noise::

        d(dh)/dt = dv - k1 e
        d(dv)/dt = df + w_v^2 dh - k2 e - a_c,     w_v^2 = -d(gamma)/dh (about 2 g / R)
        d(a_c)/dt = k3 e

    so that ``(s^3 + k1 s^2 + (k2 - w_v^2) s + k3) dh = s df``: a constant accelerometer
    error ``df`` leaves no height error in the steady state. Placing the three roots at
    ``-1/tau`` gives ``k1 = 3/tau``, ``k2 = 3/tau^2 + w_v^2``, ``k3 = 1/tau^3``.

    Parameters
    ----------
    time_constant_s : float
        ``tau`` [s], > 0.
    lat_rad, h_m : float
        Where the gravity gradient ``w_v^2`` is evaluated (the kernel's normal gravity).

    Returns
    -------
    (k1 [1/s], k2 [1/s^2], k3 [1/s^3])
    """
    if not time_constant_s > 0.0:
        raise ValueError(f"time_constant_s must be > 0, got {time_constant_s!r}")
    tau = float(time_constant_s)
    return 3.0 / tau, 3.0 / tau**2 + vertical_gradient_rps2(lat_rad, h_m), 1.0 / tau**3


def vertical_gradient_rps2(lat_rad: float, h_m: float = 0.0) -> float:
    """``w_v^2 = -d(gamma)/dh`` of the navigation's normal gravity [1/s^2] (about 2 g / R).

    The free-inertial vertical channel diverges as ``exp(t / tau_v)`` with
    ``tau_v = 1 / w_v`` (about 9.5 min).
    """
    eps = 1.0
    return float((_gravity(lat_rad, h_m - eps) - _gravity(lat_rad, h_m + eps)) / (2.0 * eps))


def c_bs_from_encoder(axes: Sequence[str] | ArrayLike, angles_rad: ArrayLike) -> FloatArray:
    """Sensor-to-body DCM ``C_bs = R(axes[0], angle_0) @ R(axes[1], angle_1)``.

    Parameters
    ----------
    axes : sequence of str or array_like, shape (m, 3)
        Table axes, outer to inner (see :func:`table_axes`).
    angles_rad : array_like, shape (n, m) or (m,)
        Encoder angles [rad].

    Returns
    -------
    ndarray, shape (n, 3, 3) or (3, 3)
        Computed with the same scalar code as the navigation kernel.
    """
    ax = table_axes(axes)
    ang = np.asarray(angles_rad, dtype=float)
    single = ang.ndim == 1
    ang2 = np.ascontiguousarray(np.atleast_2d(ang).reshape(-1, ax.shape[0]))
    out = np.empty((ang2.shape[0], 3, 3))
    _table_dcms(ax, ax.shape[0], ang2, out)
    return out[0] if single else out


@njit(cache=True)
def _table_dcms(axes: FloatArray, naxes: int, ang: FloatArray,
                out: FloatArray) -> None:  # pragma: no cover - compiled
    tmp = np.empty((3, 3))
    tmp2 = np.empty((3, 3))
    c = np.empty((3, 3))
    a = np.zeros(MAX_AXES)
    for k in range(ang.shape[0]):
        for m in range(naxes):
            a[m] = ang[k, m]
        _table_dcm(axes, naxes, a, tmp, tmp2, c)
        out[k] = c


def unwrap_encoder(t_enc: ArrayLike, angles_rad: ArrayLike,
                   rates_rps: ArrayLike | None = None) -> FloatArray:
    """Unwrap encoder angles: each step takes the ``2 pi`` branch closest to the prediction.

    Parameters
    ----------
    t_enc : array_like, shape (m,)
        Encoder stamps [s], increasing.
    angles_rad : array_like, shape (m, n_axes)
        Angles, possibly wrapped (e.g. to (-pi, pi]).
    rates_rps : array_like, shape (m, n_axes), optional
        Axis rates; the predicted step is ``(r_j + r_j+1) / 2 (t_j+1 - t_j)`` (0 without).

    Returns
    -------
    ndarray, shape (m, n_axes)
        Continuous angles starting at the first reading [rad].
    """
    te = np.asarray(t_enc, dtype=float)
    ang = np.asarray(angles_rad, dtype=float).reshape(te.shape[0], -1)
    if te.shape[0] < 2:
        return ang.copy()
    d = np.diff(ang, axis=0)
    if rates_rps is None:
        expect = np.zeros_like(d)
    else:
        rat = np.asarray(rates_rps, dtype=float).reshape(ang.shape)
        expect = 0.5 * (rat[1:] + rat[:-1]) * np.diff(te)[:, None]
    wraps = np.floor((expect - d) / _TWO_PI + 0.5)
    if not np.any(wraps):
        return ang.copy()
    d += _TWO_PI * wraps
    return ang[0] + np.concatenate([np.zeros((1, ang.shape[1])), np.cumsum(d, axis=0)])


def interpolate_encoder(t_enc: ArrayLike, angles_rad: ArrayLike, rates_rps: ArrayLike | None,
                        t_imu: ArrayLike, unwrap: bool = True
                        ) -> tuple[FloatArray, FloatArray | None]:
    """Encoder angles (and rates) at the IMU stamps, by linear interpolation in time.

    Angles are unwrapped first (:func:`unwrap_encoder`), so readings wrapped to (-pi, pi]
    work. Stamps outside the readings are extrapolated linearly from the two nearest ones.
    Each output row depends only on the two readings around it.

    Parameters
    ----------
    t_enc : array_like, shape (m,)
        Encoder stamps [s], increasing.
    angles_rad : array_like, shape (m, n_axes)
    rates_rps : array_like, shape (m, n_axes), optional
    t_imu : array_like, shape (n,)
        IMU stamps [s] (same time base as ``t_enc``).
    unwrap : bool
        False when the angles are already continuous (skips the unwrapping pass).

    Returns
    -------
    angles : ndarray, shape (n, n_axes)
        Unwrapped angles [rad].
    rates : ndarray, shape (n, n_axes) or None
    """
    te = np.asarray(t_enc, dtype=float)
    ang = np.asarray(angles_rad, dtype=float).reshape(te.shape[0], -1)
    if unwrap:
        ang = unwrap_encoder(te, ang, rates_rps)
    ti = np.atleast_1d(np.asarray(t_imu, dtype=float))
    rat = None if rates_rps is None else np.asarray(rates_rps, dtype=float).reshape(ang.shape)
    if te.shape[0] == 1:
        out_a = np.repeat(ang, ti.shape[0], axis=0)
        out_r = None if rat is None else np.repeat(rat, ti.shape[0], axis=0)
        return out_a, out_r
    j = np.clip(np.searchsorted(te, ti, side="right") - 1, 0, te.shape[0] - 2)
    w = ((ti - te[j]) / (te[j + 1] - te[j]))[:, None]
    out_a = ang[j] + w * (ang[j + 1] - ang[j])
    out_r = None if rat is None else rat[j] + w * (rat[j + 1] - rat[j])
    return out_a, out_r


@dataclass(frozen=True, eq=False)
class NavStates:
    """Navigation solution at a set of IMU stamps.

    Attributes
    ----------
    t_s : ndarray, shape (n,)
        Stamps [s].
    C_ns : ndarray, shape (n, 3, 3)
        Sensor-to-NED DCM (the integrated attitude).
    C_nb : ndarray, shape (n, 3, 3)
        Body-to-NED DCM, ``C_ns @ C_sb(encoder)``.
    v_n : ndarray, shape (n, 3)
        Velocity relative to the Earth, NED [m/s].
    lat_rad, lon_rad : ndarray, shape (n,)
        Geodetic latitude and longitude [rad] (longitude not wrapped).
    h_m : ndarray, shape (n,)
        Ellipsoidal height [m].
    """

    t_s: FloatArray
    C_ns: FloatArray
    C_nb: FloatArray
    v_n: FloatArray
    lat_rad: FloatArray
    lon_rad: FloatArray
    h_m: FloatArray

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @staticmethod
    def concatenate(parts: Sequence[NavStates]) -> NavStates:
        """Join consecutive solutions (e.g. the batches of a stream)."""
        return NavStates(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                           ("t_s", "C_ns", "C_nb", "v_n", "lat_rad", "lon_rad", "h_m")))


def _bits(a: NDArray[Any]) -> NDArray[np.int64]:
    return np.ascontiguousarray(a).view(np.int64)


class _ExactMemo:
    """Values by ``(first stamp, n)``, each kept with the bits of what it was computed from.

    :meth:`get` returns a value only when those bits are the same again; :meth:`room` and
    :meth:`put` keep at most ``max_samples`` samples (a key met again is replaced in place).
    """

    def __init__(self, max_samples: int) -> None:
        self.max_samples = int(max_samples)
        self.kept_samples = 0
        self._entries: dict[tuple[float, int], tuple[list[NDArray[np.int64]], Any]] = {}

    def get(self, key: tuple[float, int], bits: list[NDArray[np.int64]]) -> Any:
        entry = self._entries.get(key)
        if entry is not None and len(entry[0]) == len(bits) and all(
                np.array_equal(a, b) for a, b in zip(entry[0], bits, strict=True)):
            return entry[1]
        return None

    def room(self, key: tuple[float, int]) -> bool:
        return key in self._entries or self.kept_samples + key[1] <= self.max_samples

    def put(self, key: tuple[float, int], bits: list[NDArray[np.int64]], value: Any) -> None:
        if key not in self._entries:
            self.kept_samples += key[1]
        self._entries[key] = ([b.copy() for b in bits], value)


class TableMemo:
    """The table's part of the increments, kept for navigators that meet the same table.

    On a turning table the body-frame increments of a sample are
    ``A^-1 (dtheta - table rotation) h`` and ``A^-1 dv h``, where ``A`` (the mean of
    ``C_sb`` over the interval) and the table's rotation come from the encoder alone: three
    Gauss-Legendre points of the table's motion, ``C_bs`` and a 3x3 inverse, about 40 % of a
    RINS step. The runs of a campaign cell share their encoder readings (the noise and the
    unit differ, the table does not), so the first run keeps these per sample and the next
    ones read them back.

    An entry is reused only when everything it was computed from is the same to the bit: the
    stamps, the encoder angles and rates of the batch, the stamp and encoder reading of the
    state before it, the axes and the navigator's flags. The result is then bit-identical to
    a computation without the memo (the same numbers, read instead of recomputed).

    Parameters
    ----------
    max_samples : int
        Samples kept at most (168 bytes each); batches beyond are computed, not kept.
    """

    def __init__(self, max_samples: int = 1_000_000) -> None:
        self.hits = 0
        self._rows = _ExactMemo(max_samples)
        self._interp = _ExactMemo(max_samples)

    @property
    def kept_samples(self) -> int:
        """Samples whose table rows are kept."""
        return self._rows.kept_samples

    def interpolate(self, t_enc: FloatArray, angles_rad: FloatArray,
                    rates_rps: FloatArray | None,
                    t_imu: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """:func:`interpolate_encoder` (``unwrap=False``) of the same readings, kept.

        The result of readings and stamps met before (to the bit) is returned again, not
        recomputed; while there is room, new ones are kept (their arrays are never written).
        """
        if not t_imu.shape[0]:
            return interpolate_encoder(t_enc, angles_rad, rates_rps, t_imu, unwrap=False)
        key = (float(t_imu[0]), int(t_imu.shape[0]))
        inputs = [t_enc, angles_rad, t_imu] + ([] if rates_rps is None else [rates_rps])
        bits = [_bits(a) for a in inputs]
        out = self._interp.get(key, bits)
        if out is None:
            out = interpolate_encoder(t_enc, angles_rad, rates_rps, t_imu, unwrap=False)
            if self._interp.room(key):
                self._interp.put(key, bits, out)
        return out

    def lookup(self, inputs: Sequence[NDArray[Any]], n: int
               ) -> tuple[int, FloatArray]:
        """Mode of the kernel for a batch of ``n`` samples and the rows it reads or fills.

        Returns ``(_T_REUSE, rows)`` for a batch met before, ``(_T_STORE, rows)`` for a new
        one while there is room (``rows`` is filled by the kernel and kept), else
        ``(_T_COMPUTE, empty)``.
        """
        key = (float(inputs[0][0]), n)
        bits = [_bits(a) for a in inputs]
        rows = self._rows.get(key, bits)
        if rows is not None:
            self.hits += 1
            return _T_REUSE, rows
        if not self._rows.room(key):
            return _T_COMPUTE, _NO_TABLE
        rows = np.empty((n, _N_D))
        self._rows.put(key, bits, rows)
        return _T_STORE, rows


_NO_TABLE = np.zeros((0, _N_D))


class Navigator:
    """Stateful strapdown navigator (CINS or RINS), chunk-invariant to the last bit.

    Parameters
    ----------
    t0_s : float
        Stamp of the initial state [s] (the first sample covers ``(t0_s, t_1]``).
    C_nb0 : array_like, shape (3, 3)
        Initial body attitude (body to NED).
    v_n0 : array_like, shape (3,)
        Initial velocity, NED [m/s].
    lat0_rad, lon0_rad, h0_m : float
        Initial position (WGS-84).
    axes : sequence of str or array_like, shape (m, 3)
        Turntable axes outer to inner (:func:`table_axes`); ``()`` for a CINS (``C_bs = I``).
    angles0_rad : array_like, shape (m,)
        Encoder angles at ``t0_s``.
    rates0_rps : array_like, shape (m,), optional
        Encoder rates at ``t0_s``; give rates here and in every :meth:`update`, or never.
    earth_model : EarthModel
        ``EarthModel(rotation=False)`` removes the Earth rate from the navigation.
    coning_correction, sculling_correction : bool
        Two-sample coning correction; rotation and sculling corrections of the velocity.
    table_aided : bool
        Form the body-frame increments with the encoder's table motion (module docstring);
        False applies the textbook algorithms to the raw sensor increments (for comparison).
    samples : {"mean", "instantaneous"}
        What :meth:`update_rates` receives: means over each interval (``"increment"`` IMU
        output; exact) or values at the stamps (``"rate"`` output). Instantaneous samples
        are demodulated to the body frame at their stamps and integrated with the
        trapezoidal rule (the first interval with the rectangular one): on a turning table a
        rectangular ``rate * h`` would lag the sensor frame by half an interval.
    vertical_channel : {"free", "fixed", "aided"}
        ``free``: pure inertial height (unstable, time constant about 9.5 min from the
        gravity gradient). ``fixed``: height held at ``fixed_height_m`` and the down velocity
        at 0 after every step (a ship at sea level, a static base). ``aided``: a third-order
        loop damped by the height measurements of ``height_source`` with the gains
        ``vertical_gains`` (docs/vertical-channel.md).
    table_memo : TableMemo, optional
        Shared by navigators on the same table (a campaign cell's runs): the table's part of
        the increments is computed once (mean samples; the result does not depend on it).
    fixed_height_m : float, optional
        Height held by ``fixed`` [m]; default ``h0_m``.
    vertical_gains : tuple of 3 float, optional
        ``(k1 [1/s], k2 [1/s^2], k3 [1/s^3])`` of ``aided``; default
        :func:`vertical_loop_gains` with a 100 s time constant at ``lat0_rad, h0_m``.
    height_source : callable, optional
        Required by ``aided``: ``height_source(t_s) -> h_m``, shape (n,) -> (n,), the
        measured height at each sample stamp or NaN where there is no measurement. Called
        once per :meth:`update` on its stamps, so it must depend on the stamps only (then
        the chunk invariance holds).

    Notes
    -----
    Initialization is perfect (the true state); ``C_ns0 = C_nb0 @ C_bs(angles0)``.
    """

    def __init__(
        self, t0_s: float, C_nb0: ArrayLike, v_n0: ArrayLike, lat0_rad: float,
        lon0_rad: float, h0_m: float, *, axes: Sequence[str] | ArrayLike = (),
        angles0_rad: ArrayLike = (), rates0_rps: ArrayLike | None = None,
        earth_model: EarthModel | None = None, coning_correction: bool = True,
        sculling_correction: bool = True, table_aided: bool = True,
        samples: str = "mean", vertical_channel: str = "free",
        fixed_height_m: float | None = None,
        vertical_gains: tuple[float, float, float] | None = None,
        height_source: Callable[[FloatArray], FloatArray] | None = None,
        table_memo: TableMemo | None = None,
    ) -> None:
        if samples not in SAMPLE_KINDS:
            raise ValueError(f"samples must be one of {', '.join(SAMPLE_KINDS)}, not {samples!r}")
        if vertical_channel not in VERTICAL_CHANNELS:
            raise ValueError(f"vertical_channel must be one of {', '.join(VERTICAL_CHANNELS)}, "
                             f"not {vertical_channel!r}")
        if vertical_channel == "aided" and height_source is None:
            raise ValueError("vertical_channel 'aided' needs a height_source")
        self.vertical_channel = vertical_channel
        self.height_source = height_source
        self.table_memo = table_memo
        gains = (vertical_loop_gains(100.0, float(lat0_rad), float(h0_m))
                 if vertical_gains is None else tuple(float(g) for g in vertical_gains))
        self._vpar = np.array([*gains, float(h0_m if fixed_height_m is None
                                             else fixed_height_m)])
        self.samples = samples
        self.axes = table_axes(axes)
        self.n_axes = int(self.axes.shape[0])
        a0 = np.asarray(angles0_rad, dtype=float).reshape(-1)
        if a0.shape[0] != self.n_axes:
            raise ValueError(f"angles0_rad needs {self.n_axes} values, got {a0.shape[0]}")
        self.has_rates = rates0_rps is not None
        r0 = np.zeros(self.n_axes) if rates0_rps is None else np.asarray(
            rates0_rps, dtype=float).reshape(self.n_axes)
        self.earth_model = EarthModel() if earth_model is None else earth_model
        self._flags = np.zeros(_N_FLAGS, dtype=np.int64)
        self._flags[_F_CONING] = int(coning_correction)
        self._flags[_F_SCULLING] = int(sculling_correction)
        self._flags[_F_AIDED] = int(table_aided)
        self._flags[_F_HAS_RATES] = int(self.has_rates)
        self._flags[_F_INSTANT] = int(samples == "instantaneous")
        self._flags[_F_VERT] = VERTICAL_CHANNELS.index(vertical_channel)
        self._axes_c = np.ascontiguousarray(self.axes if self.n_axes else np.zeros((1, 3)))
        C_nb0 = np.asarray(C_nb0, dtype=float).reshape(3, 3)
        C_ns0 = C_nb0 @ c_bs_from_encoder(self.axes, a0) if self.n_axes else C_nb0.copy()
        st = np.zeros(_STATE_LEN)
        st[_S_T] = float(t0_s)
        st[_S_C:_S_C + 9] = C_ns0.ravel()
        st[_S_V:_S_V + 3] = np.asarray(v_n0, dtype=float).reshape(3)
        st[_S_LAT], st[_S_LON], st[_S_H] = float(lat0_rad), float(lon0_rad), float(h0_m)
        st[_S_ANG:_S_ANG + self.n_axes] = a0
        st[_S_RATE:_S_RATE + self.n_axes] = r0
        st[_S_TM] = float(t0_s)
        self._state = st
        self._count = np.zeros(1, dtype=np.int64)

    # -- state ---------------------------------------------------------------------------
    @property
    def count(self) -> int:
        """Number of samples integrated so far."""
        return int(self._count[0])

    @property
    def t_s(self) -> float:
        """Stamp of the current state [s]."""
        return float(self._state[_S_T])

    @property
    def C_ns(self) -> FloatArray:
        """Current sensor attitude, shape (3, 3)."""
        return self._state[_S_C:_S_C + 9].reshape(3, 3).copy()

    @property
    def C_nb(self) -> FloatArray:
        """Current body attitude, shape (3, 3)."""
        a = self._state[_S_ANG:_S_ANG + self.n_axes]
        return self.C_ns @ c_bs_from_encoder(self.axes, a).T if self.n_axes else self.C_ns

    @property
    def angles_rad(self) -> FloatArray:
        """Encoder angles of the current state [rad], shape (m,)."""
        return self._state[_S_ANG:_S_ANG + self.n_axes].copy()

    @property
    def v_n(self) -> FloatArray:
        """Current velocity, NED [m/s]."""
        return self._state[_S_V:_S_V + 3].copy()

    @property
    def position(self) -> tuple[float, float, float]:
        """Current ``(lat_rad, lon_rad, h_m)``."""
        return (float(self._state[_S_LAT]), float(self._state[_S_LON]),
                float(self._state[_S_H]))

    def correct(self, psi_n_rad: ArrayLike, dv_n_mps: ArrayLike, dr_ned_m: ArrayLike) -> None:
        """Remove estimated errors from the current state (closed-loop feedback of a filter).

        Parameters
        ----------
        psi_n_rad : array_like, shape (3,)
            Attitude error about N [rad], ``C_nb,est = exp([psi x]) C_nb,true`` (the
            convention of :mod:`rins_nav.core.nav_errors`); the sensor attitude becomes
            ``exp(-[psi x]) C_ns``.
        dv_n_mps : array_like, shape (3,)
            Velocity error ``v_est - v_true``, NED [m/s].
        dr_ned_m : array_like, shape (3,)
            Position error, the NED offset of the estimate from the truth [m].
        """
        st = self._state
        c = st[_S_C:_S_C + 9].reshape(3, 3)
        corr = rotvec_to_dcm(-np.asarray(psi_n_rad, dtype=float).reshape(3))
        st[_S_C:_S_C + 9] = (corr @ c).ravel()
        st[_S_V:_S_V + 3] -= np.asarray(dv_n_mps, dtype=float).reshape(3)
        lat, lon, h = earth.offset_position(float(st[_S_LAT]), float(st[_S_LON]),
                                            float(st[_S_H]),
                                            -np.asarray(dr_ned_m, dtype=float).reshape(3))
        st[_S_LAT], st[_S_LON], st[_S_H] = float(lat), float(lon), float(h)

    def set_attitude(self, C_nb: ArrayLike, v_n: ArrayLike | None = None) -> None:
        """Replace the attitude (and optionally the velocity), e.g. after an alignment.

        Parameters
        ----------
        C_nb : array_like, shape (3, 3)
            Body-to-NED DCM at the current stamp (the sensor attitude follows from the
            current encoder angles).
        v_n : array_like, shape (3,), optional
            Velocity, NED [m/s].
        """
        st = self._state
        c_nb = np.asarray(C_nb, dtype=float).reshape(3, 3)
        a = st[_S_ANG:_S_ANG + self.n_axes]
        c_ns = c_nb @ c_bs_from_encoder(self.axes, a) if self.n_axes else c_nb
        st[_S_C:_S_C + 9] = c_ns.ravel()
        if v_n is not None:
            st[_S_V:_S_V + 3] = np.asarray(v_n, dtype=float).reshape(3)

    def snapshot(self) -> tuple[FloatArray, int]:
        """Copy of the whole internal state (for :meth:`restore`)."""
        return self._state.copy(), self.count

    def restore(self, snap: tuple[FloatArray, int]) -> None:
        """Return to a state taken with :meth:`snapshot`."""
        self._state[:] = snap[0]
        self._count[0] = snap[1]

    # -- integration -----------------------------------------------------------------------
    def update(self, t_s: ArrayLike, dtheta_s: ArrayLike, dv_s: ArrayLike,
               angles_rad: ArrayLike | None = None,
               rates_rps: ArrayLike | None = None) -> NavStates:
        """Integrate IMU increments.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Sample stamps [s], increasing, after the current state.
        dtheta_s : array_like, shape (n, 3)
            Angle increments over ``(t_k-1, t_k]``, sensor frame [rad].
        dv_s : array_like, shape (n, 3)
            Velocity (specific-force) increments, sensor frame [m/s].
        angles_rad : array_like, shape (n, m), optional
            Encoder angles at the stamps (required with table axes).
        rates_rps : array_like, shape (n, m), optional
            Encoder rates at the stamps (required when rates were given at start-up).

        Returns
        -------
        NavStates
            The solution at every stamp.
        """
        return self._run(t_s, dtheta_s, dv_s, angles_rad, rates_rps, rates_in=False)

    def update_rates(self, t_s: ArrayLike, omega_is_s: ArrayLike, f_s: ArrayLike,
                     angles_rad: ArrayLike | None = None,
                     rates_rps: ArrayLike | None = None,
                     rows: ArrayLike | None = None) -> NavStates:
        """Integrate IMU samples given as rates (the ``samples`` kind of the navigator).

        For mean rates the increments are ``omega * h`` and ``f * h`` with
        ``h = t_k - t_k-1`` taken from the stamps inside the kernel (exact); instantaneous
        samples are integrated as described for ``samples``. Parameters as :meth:`update`,
        with ``omega_is_s`` [rad/s] and ``f_s`` [m/s^2] of shape (n, 3), and

        rows : array_like of int, shape (r,), optional
            Positions in the batch (increasing, ``0 <= row < n``) of the samples whose
            solution is returned; default every sample. The state integrates every sample
            either way; fewer rows only save writing the rest (e.g. a stream's output rows).
        """
        return self._run(t_s, omega_is_s, f_s, angles_rad, rates_rps, rates_in=True,
                         rows=rows)

    def _run(self, t_s: ArrayLike, x_w: ArrayLike, x_f: ArrayLike, angles: ArrayLike | None,
             rates: ArrayLike | None, rates_in: bool,
             rows: ArrayLike | None = None) -> NavStates:
        t = np.ascontiguousarray(np.atleast_1d(np.asarray(t_s, dtype=float)))
        n = t.shape[0]
        xw = np.ascontiguousarray(np.asarray(x_w, dtype=float).reshape(n, 3))
        xf = np.ascontiguousarray(np.asarray(x_f, dtype=float).reshape(n, 3))
        m = self.n_axes
        if m:
            if angles is None:
                raise ValueError("this navigator has table axes: pass the encoder angles")
            ang = np.ascontiguousarray(np.asarray(angles, dtype=float).reshape(n, m))
        else:
            ang = np.zeros((n, 1))
        if self.has_rates and m:
            if rates is None:
                raise ValueError("encoder rates were given at start-up: pass them every time")
            rat = np.ascontiguousarray(np.asarray(rates, dtype=float).reshape(n, m))
        else:
            rat = np.zeros((n, max(m, 1)))
        if n and not (t[0] > self._state[_S_T] and np.all(np.diff(t) > 0.0)):
            raise ValueError("IMU stamps must increase and follow the current state")
        if rows is None:
            pick = np.arange(n, dtype=np.int64)
        else:
            pick = np.ascontiguousarray(np.asarray(rows, dtype=np.int64).reshape(-1))
            if pick.shape[0] and not (pick[0] >= 0 and pick[-1] < n
                                      and np.all(np.diff(pick) > 0)):
                raise ValueError(f"rows must increase within 0..{n - 1}")
        flags = self._flags.copy()
        flags[_F_RATES_IN] = int(rates_in)
        r = pick.shape[0]
        out_cns = np.empty((r, 3, 3))
        out_cnb = np.empty((r, 3, 3))
        out_v = np.empty((r, 3))
        out_pos = np.empty((r, 3))
        if self.height_source is not None and self.vertical_channel == "aided":
            h_meas = np.ascontiguousarray(np.asarray(self.height_source(t.copy()),
                                                     dtype=float).reshape(n))
        else:
            h_meas = np.full(n, np.nan)
        dem = _NO_TABLE
        if (self.table_memo is not None and n and m and self._flags[_F_AIDED]
                and not (self._flags[_F_INSTANT] and rates_in)):
            st = self._state
            flags[_F_TABLE], dem = self.table_memo.lookup(
                (t, ang, rat, st[_S_T:_S_T + 1], st[_S_ANG:_S_ANG + m],
                 st[_S_RATE:_S_RATE + m], self._axes_c, flags), n)
        _navigate(t, xw, xf, ang, rat, self._axes_c, m, flags, self.earth_model.omega_ie_rps,
                  self._state, self._count, out_cns, out_cnb, out_v, out_pos, self._vpar,
                  h_meas, dem, pick)
        return NavStates(t_s=t[pick], C_ns=out_cns, C_nb=out_cnb, v_n=out_v,
                         lat_rad=out_pos[:, 0].copy(), lon_rad=out_pos[:, 1].copy(),
                         h_m=out_pos[:, 2].copy())
