"""IMU: sensor truth, the paper's error model (5)-(8), noise, and the sample generator.

Sensor truth (zero lever arm, as the paper's eq. (36)) from the body motion and the table::

    omega_is_s = C_sb omega_ib_b + omega_bs_s        f_s = C_sb f_b

Error model, the paper's eqs. (5)-(8), in the sensor frame S, for gyros (g) and
accelerometers (a)::

    measured = true + bias + (S + M) true + white noise + Gauss-Markov bias

with ``S = diag(k_x, k_y, k_z)`` and ``M`` the off-diagonal misalignment matrix
``M[i, j] = k_ij`` (the output of axis i picks up ``k_ij`` times the true input along axis
j). The six misalignment parameters are ordered ``xy, xz, yx, yz, zx, zy``.

Noise (beyond the paper): white noise of density ``N`` (angle / velocity random walk) gives
a sample standard deviation ``N / sqrt(dt)`` for both output kinds; the bias instability is a
first-order Gauss-Markov process ``b_k = phi b_{k-1} + sigma sqrt(1 - phi^2) w_k``,
``phi = exp(-dt / tau)``, started from its stationary distribution, so that its standard
deviation is ``sigma`` at all times. A datasheet "bias instability" (the Allan-deviation
floor) is used as ``sigma`` directly; the Allan floor of this process is about
``0.62 sigma``, so this is a slightly conservative reading.

Output kinds: ``"increment"`` — the sample stamped ``t_k`` is the exact mean over
``(t_{k-1}, t_k]`` of the measured rate and specific force (an increment divided by ``dt``),
integrated with 5-point Gauss-Legendre quadrature on each smooth piece of the interval;
``"rate"`` — the instantaneous value at ``t_k``. The error model is linear, so it maps mean
true values to mean measured values exactly.

Rate random walk (beyond the paper): a bias that starts at zero and walks,
``r_k = r_{k-1} + K sqrt(dt) w_k``, held over each sample (Allan slope +1/2,
``sigma(tau) = K sqrt(tau / 3)``); rotation cannot average it away because it keeps changing.

Population of units (campaigns): the ``imu.*_sigma_*`` parameters are 1-sigma spreads of the
turn-on biases, scale factors and misalignments. Each run draws its unit once
(:func:`draw_unit`: 24 normals in the order gyro bias, accel bias, gyro scale factor, accel
scale factor, gyro misalignment, accel misalignment) and adds ``sigma * z`` to the nominal
values; with every sigma zero nothing is drawn and the unit is the nominal one.

Random numbers: three independent streams from :func:`run_seed_sequences` (``imu.seed`` and
``imu.run``): the noise stream, the unit stream and the rate-random-walk stream. For a single
run (``run = -1``) the noise stream is ``SeedSequence(seed)``, i.e. exactly
``numpy.random.default_rng(seed)`` as before; run ``i >= 0`` of a campaign uses
``SeedSequence(seed, spawn_key=(i, 0|1|2))``, so a run is the same whatever else is running.
On the noise stream, when white noise or Gauss-Markov is enabled, the stationary
Gauss-Markov states are drawn first (6 normals), then each chunk of ``k`` samples draws
``(k, 12)`` normals in C order (gyro white, accel white, gyro GM drive, accel GM drive; 3
axes each); the rate random walk draws ``(k, 6)`` per chunk from its own stream. The streams
are therefore independent of how the samples are chunked, and every operation is row-wise:
any chunking gives bit-identical samples.

Times are seconds since the scenario start unless stated otherwise; stamps are
``epoch_s + k * dt_s``.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rins_sim.world import earth, normals
from rins_sim.world.body_motion import BodyMotion
from rins_sim.world.turntable import TurntableMotion

if TYPE_CHECKING:
    from rins_sim.world.scenario import ImuConfig

FloatArray = NDArray[np.float64]

DPH_TO_RPS = np.pi / 180.0 / 3600.0
"""deg/h -> rad/s."""
DPSH_TO_RPSS = np.pi / 180.0 / 60.0
"""deg/sqrt(h) -> rad/sqrt(s) (angle random walk)."""
MPSPH_TO_MPSSS = 1.0 / 60.0
"""m/s/sqrt(h) -> m/s/sqrt(s) (velocity random walk)."""
PPM = 1e-6
"""ppm -> fraction."""
DPHPSH_TO_RPSPSS = DPH_TO_RPS / 60.0
"""deg/h/sqrt(h) -> rad/s/sqrt(s) (rate random walk)."""
MPS2PSH_TO_MPS2PSS = 1.0 / 60.0
"""m/s^2/sqrt(h) -> m/s^2/sqrt(s) (accelerometer rate random walk)."""

UNIT_DRAWS = 24
"""Normals drawn per unit: 3 + 3 biases, 3 + 3 scale factors, 6 + 6 misalignments."""

MISALIGNMENT_ORDER: tuple[tuple[int, int], ...] = ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))
"""(row i, column j) of the six misalignment parameters ``xy, xz, yx, yz, zx, zy``."""

OUTPUTS: tuple[str, ...] = ("increment", "rate")
"""IMU output kinds."""

GL_NODES = 5
"""Gauss-Legendre points per smooth piece of a sampling interval (the general rule)."""
GL_NODES_FEW = 3
"""Gauss-Legendre points where the motion is slow against the interval (``GL3_MAX_PHASE``)."""
GL3_MAX_PHASE = 0.024
"""Largest ``omega h`` [rad] for which :data:`GL_NODES_FEW` points are exact to rounding.

The ``n``-point rule's error on the mean of a component at angular frequency ``omega`` over
an interval ``h`` is at most ``c_n (omega h)^(2 n)`` of its amplitude, with
``c_n = (n!)^4 / ((2n + 1) ((2n)!)^3)``; ``c_3 = 5.0e-7``, so ``omega h <= 0.024`` keeps it
under 1e-16, below float64 rounding (test: ``test_imu_model.py``).
"""
_GL_RULES = {n: np.polynomial.legendre.leggauss(n) for n in (GL_NODES_FEW, GL_NODES)}

_BLOCK = 1 << 16
"""Samples generated per internal block (memory bound; results do not depend on it)."""


def scale_factor_matrix(ppm: ArrayLike) -> FloatArray:
    """``S = diag(k_x, k_y, k_z)`` from scale-factor errors [ppm], shape (3, 3) [-]."""
    return np.diag(np.asarray(ppm, dtype=float) * PPM)


def misalignment_matrix(ppm: ArrayLike) -> FloatArray:
    """Misalignment matrix ``M`` (eqs. (7)/(8)) from ``[xy, xz, yx, yz, zx, zy]`` [ppm].

    Returns
    -------
    ndarray, shape (3, 3)
        ``M[i, j] = k_ij`` [-], zero diagonal.
    """
    k = np.asarray(ppm, dtype=float) * PPM
    M = np.zeros((3, 3))
    for value, (i, j) in zip(k, MISALIGNMENT_ORDER, strict=True):
        M[i, j] = value
    return M


def run_seed_sequences(seed: int, run: int = -1) -> dict[str, np.random.SeedSequence]:
    """The random streams of one run: ``noise``, ``unit`` and ``rrw`` seed sequences.

    Parameters
    ----------
    seed : int
        ``imu.seed`` (the campaign seed).
    run : int
        ``imu.run``: -1 for a single run, ``i >= 0`` for run ``i`` of a campaign.

    Returns
    -------
    dict
        ``noise`` (white noise and Gauss-Markov; ``SeedSequence(seed)`` for ``run = -1``,
        which is what ``default_rng(seed)`` uses), ``unit`` (the turn-on draw of
        :func:`draw_unit`) and ``rrw`` (rate random walk). For ``run = -1`` the latter two
        are ``SeedSequence(seed, spawn_key=(0,))`` and ``(1,)``; for run ``i`` the three are
        ``SeedSequence(seed, spawn_key=(i, 0))``, ``(i, 1)`` and ``(i, 2)``: the children of
        the run's own ``SeedSequence(seed, spawn_key=(i,))``, never used directly.
    """
    ss = np.random.SeedSequence
    if run < 0:
        return {"noise": ss(seed), "unit": ss(seed, spawn_key=(0,)),
                "rrw": ss(seed, spawn_key=(1,))}
    return {name: ss(seed, spawn_key=(run, j)) for j, name in enumerate(("noise", "unit", "rrw"))}


def unit_sigmas(cfg: ImuConfig) -> FloatArray:
    """The 24 turn-on 1-sigmas of a config in :func:`draw_unit`'s order (scenario units)."""
    return np.concatenate([cfg.gyro_bias_sigma_dph, cfg.accel_bias_sigma_mps2,
                           cfg.gyro_scale_factor_sigma_ppm, cfg.accel_scale_factor_sigma_ppm,
                           cfg.gyro_misalignment_sigma_ppm,
                           cfg.accel_misalignment_sigma_ppm]).astype(float)


def draw_unit(cfg: ImuConfig) -> dict[str, FloatArray]:
    """The turn-on errors of the run's unit, in the scenario's units.

    Parameters
    ----------
    cfg : ImuConfig
        Nominal values, their 1-sigmas, ``seed`` and ``run``.

    Returns
    -------
    dict
        ``gyro_bias_dph`` (3,), ``accel_bias_mps2`` (3,), ``gyro_scale_factor_ppm`` (3,),
        ``accel_scale_factor_ppm`` (3,), ``gyro_misalignment_ppm`` (6,),
        ``accel_misalignment_ppm`` (6,): ``nominal + sigma * z`` with ``z`` the first
        :data:`UNIT_DRAWS` normals of the unit stream, or the nominal values themselves
        (nothing drawn) when every sigma is zero.
    """
    nominal = {
        "gyro_bias_dph": cfg.gyro_bias_dph, "accel_bias_mps2": cfg.accel_bias_mps2,
        "gyro_scale_factor_ppm": cfg.gyro_scale_factor_ppm,
        "accel_scale_factor_ppm": cfg.accel_scale_factor_ppm,
        "gyro_misalignment_ppm": cfg.gyro_misalignment_ppm,
        "accel_misalignment_ppm": cfg.accel_misalignment_ppm,
    }
    out = {k: np.asarray(v, dtype=float) for k, v in nominal.items()}
    sig = unit_sigmas(cfg)
    if not np.any(sig > 0.0):
        return out
    z = np.random.default_rng(run_seed_sequences(cfg.seed, cfg.run)["unit"]).standard_normal(
        UNIT_DRAWS)
    i = 0
    for k, v in out.items():
        n = v.shape[0]
        out[k] = v + sig[i:i + n] * z[i:i + n]
        i += n
    return out


def _affine(bias: FloatArray, K: FloatArray, x: FloatArray) -> FloatArray:
    """``bias + K @ x`` row by row with a fixed operation order, x shape (n, 3)."""
    out = np.empty(x.shape)
    for i in range(3):
        out[:, i] = bias[i] + (K[i, 0] * x[:, 0] + K[i, 1] * x[:, 1] + K[i, 2] * x[:, 2])
    return out


@dataclass(frozen=True, eq=False)
class ImuErrorModel:
    """Deterministic sensor errors of the paper's eqs. (5)-(8), in S.

    Attributes
    ----------
    gyro_bias_rps : ndarray, shape (3,)
        ``d_g`` [rad/s].
    accel_bias_mps2 : ndarray, shape (3,)
        ``b_a`` [m/s^2].
    gyro_matrix : ndarray, shape (3, 3)
        ``S_g + M_g`` [-].
    accel_matrix : ndarray, shape (3, 3)
        ``S_a + M_a`` [-].
    """

    gyro_bias_rps: FloatArray
    accel_bias_mps2: FloatArray
    gyro_matrix: FloatArray
    accel_matrix: FloatArray

    @classmethod
    def from_params(
        cls,
        gyro_bias_dph: ArrayLike = (0.0, 0.0, 0.0),
        accel_bias_mps2: ArrayLike = (0.0, 0.0, 0.0),
        gyro_scale_factor_ppm: ArrayLike = (0.0, 0.0, 0.0),
        accel_scale_factor_ppm: ArrayLike = (0.0, 0.0, 0.0),
        gyro_misalignment_ppm: ArrayLike = (0.0,) * 6,
        accel_misalignment_ppm: ArrayLike = (0.0,) * 6,
    ) -> ImuErrorModel:
        """Build the model from the scenario's units (deg/h, m/s^2, ppm)."""
        return cls(
            gyro_bias_rps=np.asarray(gyro_bias_dph, dtype=float) * DPH_TO_RPS,
            accel_bias_mps2=np.asarray(accel_bias_mps2, dtype=float).copy(),
            gyro_matrix=scale_factor_matrix(gyro_scale_factor_ppm)
            + misalignment_matrix(gyro_misalignment_ppm),
            accel_matrix=scale_factor_matrix(accel_scale_factor_ppm)
            + misalignment_matrix(accel_misalignment_ppm),
        )

    @classmethod
    def from_config(cls, cfg: ImuConfig) -> ImuErrorModel:
        """Build the model of the ``imu`` section of a scenario: the run's unit.

        The nominal values plus the run's turn-on draw (:func:`draw_unit`; none when every
        ``*_sigma_*`` is zero).
        """
        return cls.from_params(**draw_unit(cfg))

    def gyro_error(self, omega_is_s: ArrayLike) -> FloatArray:
        """``delta omega = d_g + (S_g + M_g) omega`` [rad/s] for true rates (n, 3) or (3,)."""
        x = np.asarray(omega_is_s, dtype=float)
        return _affine(self.gyro_bias_rps, self.gyro_matrix, np.atleast_2d(x)).reshape(x.shape)

    def accel_error(self, f_s: ArrayLike) -> FloatArray:
        """``delta f = b_a + (S_a + M_a) f`` [m/s^2] for true specific forces (n, 3) or (3,)."""
        x = np.asarray(f_s, dtype=float)
        return _affine(self.accel_bias_mps2, self.accel_matrix, np.atleast_2d(x)).reshape(x.shape)


@dataclass(frozen=True)
class NoiseModel:
    """Random sensor errors (all per axis, same on the three axes).

    Attributes
    ----------
    gyro_arw_rpss : float
        Gyro white-noise density (angle random walk) [rad/sqrt(s)].
    accel_vrw_mpsss : float
        Accelerometer white-noise density (velocity random walk) [m/s/sqrt(s)].
    gyro_gm_sigma_rps, accel_gm_sigma_mps2 : float
        Standard deviations of the Gauss-Markov biases [rad/s], [m/s^2].
    gyro_gm_tau_s, accel_gm_tau_s : float
        Their correlation times [s]; a process is off when its sigma or tau is 0.
    gyro_rrw_rpsps : float
        Gyro rate random walk ``K`` [rad/s/sqrt(s)].
    accel_rrw_mps2ps : float
        Accelerometer rate random walk [m/s^2/sqrt(s)].
    """

    gyro_arw_rpss: float = 0.0
    accel_vrw_mpsss: float = 0.0
    gyro_gm_sigma_rps: float = 0.0
    gyro_gm_tau_s: float = 0.0
    accel_gm_sigma_mps2: float = 0.0
    accel_gm_tau_s: float = 0.0
    gyro_rrw_rpsps: float = 0.0
    accel_rrw_mps2ps: float = 0.0

    @classmethod
    def from_config(cls, cfg: ImuConfig) -> NoiseModel:
        """Build the noise of the ``imu`` section of a scenario (datasheet units)."""
        return cls(
            gyro_arw_rpss=cfg.gyro_arw_dpsh * DPSH_TO_RPSS,
            accel_vrw_mpsss=cfg.accel_vrw_mpsph * MPSPH_TO_MPSSS,
            gyro_gm_sigma_rps=cfg.gyro_bias_instability_dph * DPH_TO_RPS,
            gyro_gm_tau_s=cfg.gyro_bias_corr_time_s,
            accel_gm_sigma_mps2=cfg.accel_bias_instability_mps2,
            accel_gm_tau_s=cfg.accel_bias_corr_time_s,
            gyro_rrw_rpsps=cfg.gyro_rrw_dphpsh * DPHPSH_TO_RPSPSS,
            accel_rrw_mps2ps=cfg.accel_rrw_mps2psh * MPS2PSH_TO_MPS2PSS,
        )

    @property
    def enabled(self) -> bool:
        """True when any random error is non-zero."""
        return self.white_gm_enabled or self.rrw_enabled

    @property
    def white_gm_enabled(self) -> bool:
        """True when white noise or a Gauss-Markov bias is on (the noise stream is used)."""
        return (self.gyro_arw_rpss > 0.0 or self.accel_vrw_mpsss > 0.0
                or self._gm_on(self.gyro_gm_sigma_rps, self.gyro_gm_tau_s)
                or self._gm_on(self.accel_gm_sigma_mps2, self.accel_gm_tau_s))

    @property
    def rrw_enabled(self) -> bool:
        """True when a rate random walk is on (the rrw stream is used)."""
        return self.gyro_rrw_rpsps > 0.0 or self.accel_rrw_mps2ps > 0.0

    @staticmethod
    def _gm_on(sigma: float, tau: float) -> bool:
        return sigma > 0.0 and tau > 0.0


# ---------------------------------------------------------------------------------------------
# compiled sensor truth: the body kinematics and the table, node by node
#
# Each kernel below repeats, for one time, the element-wise numpy operations of
# BodyMotion.kinematics (stationary, marine), TurntableMotion.to_sensor_components and
# SensorTruth._gl_mean in the same order, so its results are the same bits (IEEE operations
# without contraction, and the same libm functions numpy calls for float64 here); the numpy
# code stays the reference, and what the compiled path does not cover goes through it.

_E2 = earth.WGS84_E2
_A = earth.WGS84_A_M
_RN_NUM = earth.WGS84_A_M * (1.0 - earth.WGS84_E2)
_SOM_K = earth._SOMIGLIANA_K
_GAMMA_E = earth.GAMMA_EQUATOR_MPS2
_G_M = earth.WGS84_OMEGA_IE_RPS**2 * earth.WGS84_A_M**2 * earth.WGS84_B_M / earth.WGS84_GM_M3PS2
_G_C1 = 2.0 / earth.WGS84_A_M
_G_C2 = 1.0 + earth.WGS84_F + _G_M
_G_C3 = 2.0 * earth.WGS84_F
_G_C4 = 3.0 / earth.WGS84_A_M**2


@numba.njit(cache=True, inline="always")
def _search_right(x: FloatArray, v: float) -> int:  # pragma: no cover - compiled
    """``numpy.searchsorted(x, v, side="right")``: the number of elements <= v."""
    lo = 0
    hi = x.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if x[mid] <= v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@numba.njit(cache=True, inline="always")
def _hermite5_1(ya0: float, ya1: float, ya2: float, yb0: float, yb1: float, yb2: float,
                a: float, b: float, t: float) -> float:  # pragma: no cover - compiled
    """``body_motion._hermite5`` for one time."""
    H = b - a
    u = (t - a) / H
    u2 = u * u
    u3 = u * u * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    h1 = u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2
    h2 = 0.5 * u2 - 1.5 * u3 + 1.5 * u3 * u - 0.5 * u3 * u2
    h3 = 1.0 - h0
    h4 = -4.0 * u3 + 7.0 * u3 * u - 3.0 * u3 * u2
    h5 = 0.5 * u3 - u3 * u + 0.5 * u3 * u2
    return (ya0 * h0 + ya1 * H * h1 + ya2 * H * H * h2
            + yb0 * h3 + yb1 * H * h4 + yb2 * H * H * h5)


@numba.njit(cache=True, inline="always")
def _marine_node(t: float, bp: FloatArray, ga: FloatArray, gb: FloatArray, gy: FloatArray,
                 w_b: FloatArray, f_b: FloatArray, course: FloatArray
                 ) -> None:  # pragma: no cover - compiled
    """``MarineBody.kinematics`` at one time into ``w_b``, ``f_b`` (see ``kernel_args``).

    ``course`` holds the last course angle and its cosine and sine: on a straight leg the
    course keeps its bits, and they are reused.
    """
    heading0, turn, yaw_rate, period, straight = bp[0], bp[1], bp[2], bp[3], bp[4]
    V, h_m, w_ie_mag = bp[5], bp[6], bp[7]
    # segment and course (StraightAndTurn._locate, _heading)
    if math.isinf(period):
        psi = heading0
        rate = 0.0
    else:
        cyc_f = math.floor(t / period)
        rem = t - cyc_f * period
        part = 1 if rem >= straight else 0
        seg = 2 * np.int64(cyc_f) + part
        cyc = seg // 2
        t_turn = cyc * period + straight
        rate = yaw_rate if seg % 2 == 1 else 0.0
        psi = heading0 + cyc * turn + rate * (t - t_turn)
    if not (psi == course[0] and math.copysign(1.0, psi) == math.copysign(1.0, course[0])):
        course[0] = psi
        course[1] = math.cos(psi)
        course[2] = math.sin(psi)
    c = course[1]
    s = course[2]
    # heave (MarineBody._osc, _height, _vel_acc)
    wh = bp[15]
    sh = math.sin(wh * t)
    ch = math.cos(wh * t)
    z = bp[14] * sh
    dz = bp[14] * wh * ch
    ddz = -bp[14] * wh * wh * sh
    v0 = V * c
    v1 = V * s
    v2 = -dz
    a0 = -V * rate * s
    a1 = V * rate * c
    a2 = -ddz
    h = h_m + z
    # latitude from the grid (StraightAndTurn._position)
    i = _search_right(ga, t) - 1
    if i < 0:
        i = 0
    if i > ga.shape[0] - 1:
        i = ga.shape[0] - 1
    lat = _hermite5_1(gy[i, 0, 0, 0], gy[i, 0, 0, 1], gy[i, 0, 0, 2], gy[i, 1, 0, 0],
                      gy[i, 1, 0, 1], gy[i, 1, 0, 2], ga[i], gb[i], t)
    # attitude (MarineBody._attitude, euler_dcm_and_rate)
    wr = bp[9]
    phi = bp[8] * math.sin(wr * t)
    dphi = bp[8] * wr * math.cos(wr * t)
    wp = bp[11]
    th = bp[10] * math.sin(wp * t)
    dth = bp[10] * wp * math.cos(wp * t)
    wy = bp[13]
    yo = bp[12] * math.sin(wy * t)
    dyo = bp[12] * wy * math.cos(wy * t)
    yaw = psi + yo
    dyaw = rate + dyo
    cf = math.cos(phi)
    sf = math.sin(phi)
    ct = math.cos(th)
    st = math.sin(th)
    cp = math.cos(yaw)
    sp = math.sin(yaw)
    C00 = ct * cp
    C01 = -cf * sp + sf * st * cp
    C02 = sf * sp + cf * st * cp
    C10 = ct * sp
    C11 = cf * cp + sf * st * sp
    C12 = -sf * cp + cf * st * sp
    C20 = -st
    C21 = sf * ct
    C22 = cf * ct
    wnb0 = dphi - dyaw * st
    wnb1 = dth * cf + dyaw * ct * sf
    wnb2 = -dth * sf + dyaw * ct * cf
    # Earth and transport rates, gravity (earth.omega_ie_n, omega_en_n, gravity_n)
    sl = math.sin(lat)
    wie0 = w_ie_mag * math.cos(lat)
    wie1 = 0.0
    wie2 = -w_ie_mag * sl
    s2 = sl * sl
    den = 1.0 - _E2 * s2
    R_e = _A / math.sqrt(den)
    R_n = _RN_NUM / den**1.5
    wen0 = v1 / (R_e + h)
    wen1 = -v0 / (R_n + h)
    wen2 = -v1 * math.tan(lat) / (R_e + h)
    g0 = _GAMMA_E * (1.0 + _SOM_K * s2) / math.sqrt(1.0 - _E2 * s2)
    g = g0 * (1.0 - _G_C1 * (_G_C2 - _G_C3 * s2) * h + _G_C4 * h * h)
    u0 = 2.0 * wie0 + wen0
    u1 = 2.0 * wie1 + wen1
    u2 = 2.0 * wie2 + wen2
    fn0 = a0 + (u1 * v2 - u2 * v1) - 0.0
    fn1 = a1 + (u2 * v0 - u0 * v2) - 0.0
    fn2 = a2 + (u0 * v1 - u1 * v0) - g
    x0 = wie0 + wen0
    x1 = wie1 + wen1
    x2 = wie2 + wen2
    # C_bn (.) : einsum("nji,nj->ni") sums j = 0, 1, 2 in order
    w_b[0] = C00 * x0 + C10 * x1 + C20 * x2 + wnb0
    w_b[1] = C01 * x0 + C11 * x1 + C21 * x2 + wnb1
    w_b[2] = C02 * x0 + C12 * x1 + C22 * x2 + wnb2
    f_b[0] = C00 * fn0 + C10 * fn1 + C20 * fn2
    f_b[1] = C01 * fn0 + C11 * fn1 + C21 * fn2
    f_b[2] = C02 * fn0 + C12 * fn1 + C22 * fn2


@numba.njit(cache=True, nogil=True)
def _sensor_nodes(t: FloatArray, kind: int, bp: FloatArray, ga: FloatArray, gb: FloatArray,
                  gy: FloatArray, tflags: NDArray[np.int64], tsc: FloatArray,
                  start: FloatArray, advance: FloatArray, seg_start: FloatArray,
                  seg_rate: FloatArray, seg_angle: FloatArray, seg_acc: FloatArray,
                  out_w: FloatArray, out_f: FloatArray) -> None:  # pragma: no cover - compiled
    """``SensorTruth._components`` at the times ``t``: ``omega_is_s``, ``f_s`` (n, 3).

    Written into ``out_w`` and ``out_f``.

    ``kind`` and ``bp, ga, gb, gy`` from ``BodyMotion.kernel_args`` (0 stationary, 1
    marine), the rest from ``TurntableMotion.kernel_args``.
    """
    n = t.shape[0]
    nax = tflags[0]
    uniform = tflags[1] != 0
    period = tsc[0]
    has_acc = tsc[1] != 0.0
    nseg = seg_start.shape[0]
    w = np.empty(3)
    f = np.empty(3)
    ang = np.empty(2)
    rat = np.empty(2)
    eo = np.empty(3)
    wbs = np.empty(3)
    # cos and sin of the last angle of each axis: a table at rest (dwells, a CINS) keeps
    # its angle, so they are reused (the same input gives the same bits)
    last = np.full(2, np.nan)
    course = np.full(3, np.nan)
    cos_a = np.empty(2)
    sin_a = np.empty(2)
    for q in range(n):
        tq = t[q]
        if kind == 0:
            for i in range(3):
                w[i] = bp[i]
                f[i] = bp[3 + i]
        else:
            _marine_node(tq, bp, ga, gb, gy, w, f, course)
        # table angles and rates (TurntableMotion.angles, rates)
        if uniform:
            for m in range(nax):
                ang[m] = start[m] + seg_rate[0, m] * tq
                rat[m] = seg_rate[0, m]
        else:
            cyc = math.floor(tq / period)
            rem = tq - cyc * period
            j = _search_right(seg_start, rem) - 1
            if j < 0:
                j = 0
            if j > nseg - 1:
                j = nseg - 1
            tau = rem - seg_start[j]
            for m in range(nax):
                a = start[m] + cyc * advance[m] + seg_angle[j, m] + seg_rate[j, m] * tau
                if has_acc:
                    a = a + 0.5 * seg_acc[j, m] * tau * tau
                    rat[m] = seg_rate[j, m] + seg_acc[j, m] * (rem - seg_start[j])
                else:
                    rat[m] = seg_rate[j, m]
                ang[m] = a
        for m in range(nax):
            if ang[m] != last[m] or math.copysign(1.0, ang[m]) != math.copysign(1.0, last[m]):
                last[m] = ang[m]
                cos_a[m] = math.cos(ang[m])
                sin_a[m] = math.sin(ang[m])
        # body vectors into S, outer axis first (TurntableMotion.to_sensor_components)
        for m in range(nax):
            if tflags[2 + nax + m] != 0:
                continue
            c = cos_a[m]
            s = sin_a[m]
            ai = tflags[2 + m]
            jj = (ai + 1) % 3
            kk = (ai + 2) % 3
            wj = c * w[jj] + s * w[kk]
            wk = c * w[kk] - s * w[jj]
            w[jj] = wj
            w[kk] = wk
            fj = c * f[jj] + s * f[kk]
            fk = c * f[kk] - s * f[jj]
            f[jj] = fj
            f[kk] = fk
        # plus the table rate in S (omega_bs_from_angles)
        if nax == 1:
            ai = tflags[2]
            for i in range(3):
                out_w[q, i] = w[i] + (rat[0] if i == ai else 0.0)
        else:
            for i in range(3):
                eo[i] = 0.0
            eo[tflags[2]] = rat[0]
            ai = tflags[3]
            jj = (ai + 1) % 3
            kk = (ai + 2) % 3
            c = cos_a[1]
            s = -sin_a[1]
            wb0 = eo[ai]
            wbj = c * eo[jj] - s * eo[kk]
            wbk = s * eo[jj] + c * eo[kk]
            wbs[ai] = wb0 + rat[1]
            wbs[jj] = wbj
            wbs[kk] = wbk
            for i in range(3):
                out_w[q, i] = w[i] + wbs[i]
        for i in range(3):
            out_f[q, i] = f[i]


@numba.njit(cache=True, nogil=True)
def _gl_mean_nodes(w: FloatArray, f: FloatArray, m: int, gl_w: FloatArray
                   ) -> tuple[FloatArray, FloatArray]:  # pragma: no cover - compiled
    """``SensorTruth._gl_mean``'s weighted sums of node-major values (nodes * m, 3)."""
    wm = np.empty((m, 3))
    fm = np.empty((m, 3))
    nn = gl_w.shape[0]
    for r in range(m):
        for i in range(3):
            acc = gl_w[0] * w[r, i]
            acc_f = gl_w[0] * f[r, i]
            for j in range(1, nn):
                acc = acc + gl_w[j] * w[j * m + r, i]
                acc_f = acc_f + gl_w[j] * f[j * m + r, i]
            wm[r, i] = 0.5 * acc
            fm[r, i] = 0.5 * acc_f
    return wm, fm


SPLIT_NODES = 1 << 15
"""Times from which :class:`SensorTruth` (``threads = 2``) evaluates two halves at once."""

_HELPER: list[ThreadPoolExecutor] = []
"""The helper thread of the two-thread evaluation (started on first use)."""


def _helper() -> ThreadPoolExecutor:
    if not _HELPER:
        _HELPER.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="rins-truth"))
    return _HELPER[0]


class SensorTruth:
    """Error-free sensor-frame rate and specific force of an IMU on a turntable.

    Parameters
    ----------
    body : BodyMotion
    table : TurntableMotion

    Attributes
    ----------
    threads : int
        1, or 2 to evaluate large batches of the compiled path in two halves at once (a
        helper thread; every value is computed alone, so the bits do not change). 2 on a
        machine with two cores or more.
    bandwidth_rps : float or None
        The body's bandwidth plus the table's largest rate [rad/s] (None: the body states
        none); it sets the Gauss-Legendre rule (:meth:`nodes_for`).
    """

    def __init__(self, body: BodyMotion, table: TurntableMotion) -> None:
        self.body = body
        self.table = table
        self._table_args = table.kernel_args() if table.n_axes <= 2 else None
        self.threads = 2 if (os.cpu_count() or 1) >= 2 else 1
        bw = body.bandwidth_rps()
        self.bandwidth_rps = None if bw is None else bw + table.max_rate_rps()

    def nodes_for(self, interval_s: float) -> int:
        """Gauss-Legendre points per piece for intervals up to ``interval_s`` [s] long.

        :data:`GL_NODES_FEW` where ``bandwidth_rps * interval_s <= GL3_MAX_PHASE`` (exact to
        rounding, about 40 % less work), otherwise :data:`GL_NODES`; the choice depends on
        the longest interval only, so a run cut into chunks makes the same one.
        """
        if self.bandwidth_rps is not None and self.bandwidth_rps * interval_s <= GL3_MAX_PHASE:
            return GL_NODES_FEW
        return GL_NODES

    def _compiled(self, t: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        """``omega_is_s``, ``f_s`` (n, 3) at ``t`` by the compiled kernel, or None."""
        n = t.shape[0]
        if self._table_args is None or n == 0:
            return None
        body = self.body.kernel_args(float(np.max(t)))
        if body is None:
            return None
        tt = np.ascontiguousarray(t, dtype=float)
        w = np.empty((n, 3))
        f = np.empty((n, 3))
        args = (*body, *self._table_args)
        if self.threads < 2 or n < SPLIT_NODES:
            _sensor_nodes(tt, *args, w, f)
            return w, f
        half = n // 2
        other = _helper().submit(_sensor_nodes, tt[half:], *args, w[half:], f[half:])
        _sensor_nodes(tt[:half], *args, w[:half], f[:half])
        other.result()
        return w, f

    def at(self, t_s: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Instantaneous ``omega_is_s`` [rad/s] and ``f_s`` [m/s^2] at ``t_s``.

        Parameters
        ----------
        t_s : array_like, shape (n,)
            Time since the scenario start [s].

        Returns
        -------
        omega_is_s, f_s : ndarray, shape (n, 3)
        """
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        fast = self._compiled(t)
        if fast is not None:
            return fast
        w, f = self._components(t)
        n = t.shape[0]
        return (np.stack([np.broadcast_to(c, (n,)) for c in w], axis=1),
                np.stack([np.broadcast_to(c, (n,)) for c in f], axis=1))

    def _components(self, t: FloatArray) -> tuple[tuple[FloatArray, ...], tuple[FloatArray, ...]]:
        """Components (x, y, z) of ``omega_is_s`` and ``f_s`` at ``t``, shape (n,) each."""
        w_b, f_b = self.body.kinematics(t)
        (w_s, f_s), w_bs = self.table.to_sensor_components(
            t, (w_b[:, 0], w_b[:, 1], w_b[:, 2]), (f_b[:, 0], f_b[:, 1], f_b[:, 2]))
        return tuple(w_s[i] + w_bs[i] for i in range(3)), f_s

    def _gl_mean(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Gauss-Legendre mean over ``[a, b]`` (no breakpoint inside), row-wise."""
        m = a.shape[0]
        half = 0.5 * (b - a)
        mid = a + half
        nodes = self.nodes_for(2.0 * float(np.max(half))) if m else GL_NODES
        gl_x, gl_w = _GL_RULES[nodes]
        tn = (mid[None, :] + half[None, :] * gl_x[:, None]).ravel()  # node-major
        fast = self._compiled(tn)
        if fast is not None:
            return _gl_mean_nodes(fast[0], fast[1], m, gl_w)
        w, f = self._components(tn)
        out = []
        for comp in (*w, *f):
            c = np.broadcast_to(comp, tn.shape).reshape(nodes, m)
            acc = gl_w[0] * c[0]
            for j in range(1, nodes):
                acc = acc + gl_w[j] * c[j]
            out.append(0.5 * acc)
        return np.stack(out[:3], axis=1), np.stack(out[3:], axis=1)

    def mean(self, t_a: ArrayLike, t_b: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Exact means of ``omega_is_s`` and ``f_s`` over the intervals ``(t_a, t_b]``.

        Intervals that contain a rate step of the table or the body are split there and
        each piece is integrated separately, so the result is exact to rounding.

        Parameters
        ----------
        t_a, t_b : array_like, shape (n,)
            Interval ends, time since the scenario start [s], ``t_b > t_a``.

        Returns
        -------
        omega_mean, f_mean : ndarray, shape (n, 3)
            ``(1 / (t_b - t_a)) * integral`` [rad/s], [m/s^2].
        """
        a = np.atleast_1d(np.asarray(t_a, dtype=float))
        b = np.atleast_1d(np.asarray(t_b, dtype=float))
        wm, fm = self._gl_mean(a, b)
        if a.size == 0:
            return wm, fm
        lo, hi = float(np.min(a)), float(np.max(b))
        bps = np.union1d(self.table.breakpoints(lo, hi), self.body.breakpoints(lo, hi))
        if bps.size == 0:
            return wm, fm
        # Intervals (a_i, b_i) holding a breakpoint strictly inside.
        first = np.searchsorted(bps, a, side="right")
        last = np.searchsorted(bps, b, side="left")
        for i in np.nonzero(last > first)[0]:
            edges = np.concatenate([[a[i]], bps[first[i]:last[i]], [b[i]]])
            pw, pf = self._gl_mean(edges[:-1], edges[1:])
            frac = (edges[1:] - edges[:-1]) / (b[i] - a[i])
            acc_w = frac[0] * pw[0]
            acc_f = frac[0] * pf[0]
            for j in range(1, frac.shape[0]):
                acc_w = acc_w + frac[j] * pw[j]
                acc_f = acc_f + frac[j] * pf[j]
            wm[i] = acc_w
            fm[i] = acc_f
        return wm, fm


@numba.njit(cache=True, nogil=True)
def _measure(w_true: FloatArray, f_true: FloatArray, bias: FloatArray, K: FloatArray,
             stream: NDArray[np.uint64], white: FloatArray, phi: FloatArray, q: FloatArray,
             state: FloatArray, noise_on: bool, rrw_stream: NDArray[np.uint64],
             rrw: FloatArray, rrw_state: FloatArray,
             rrw_on: bool) -> tuple[FloatArray, FloatArray]:
    """Measured samples, row by row (compiled; ``state`` and the generators advance).

    Channel ``c`` (0-2 gyro x, y, z; 3-5 accelerometer x, y, z) of row ``k``::

        x = true + (bias_c + sum_j K[c, j] true_j) + white_c z[k, c] + b_c
        b_c = phi_c b_c + q_c z[k, 6 + c]          (before use)
        x = x + r_c,  r_c = r_c + rrw_c zr[k, c]    (before use; rate random walk)

    ``K`` is (6, 3): rows 0-2 the gyro ``S + M``, rows 3-5 the accelerometer one. ``z`` and
    ``zr`` are the standard normals of the PCG64 streams ``stream`` and ``rrw_stream``
    (:mod:`rins_sim.world.normals`, advanced in place), 12 and 6 a row, drawn row by row in
    the order of NumPy's ``standard_normal((n, 12))`` from the same state (the same numbers),
    without holding them in memory.
    """  # pragma: no cover - compiled
    n = w_true.shape[0]
    w = np.empty((n, 3))
    f = np.empty((n, 3))
    z = np.zeros(12)
    zr = np.zeros(6)
    for k in range(n):
        if noise_on:
            for c in range(12):
                z[c] = normals.standard_normal(stream)
        if rrw_on:
            for c in range(6):
                zr[c] = normals.standard_normal(rrw_stream)
        for c in range(6):
            if c < 3:
                x = w_true[k, 0]
                y = w_true[k, 1]
                zz = w_true[k, 2]
                tv = w_true[k, c]
            else:
                x = f_true[k, 0]
                y = f_true[k, 1]
                zz = f_true[k, 2]
                tv = f_true[k, c - 3]
            err = bias[c] + (K[c, 0] * x + K[c, 1] * y + K[c, 2] * zz)
            val = tv + err
            if noise_on:
                state[c] = phi[c] * state[c] + q[c] * z[6 + c]
                val = val + white[c] * z[c] + state[c]
            if rrw_on:
                rrw_state[c] = rrw_state[c] + rrw[c] * zr[c]
                val = val + rrw_state[c]
            if c < 3:
                w[k, c] = val
            else:
                f[k, c - 3] = val
    return w, f


@dataclass(frozen=True)
class ImuSamples:
    """A chunk of IMU samples.

    Attributes
    ----------
    k : ndarray of int64, shape (n,)
        Sample indices (``1, 2, ...``); the sample k is stamped ``epoch_s + k * dt_s``.
    t_s : ndarray, shape (n,)
        Stamps [s] (``epoch_s + k * dt_s``).
    omega_is_s : ndarray, shape (n, 3)
        Measured angular rate of S relative to inertial space, in S [rad/s] (a mean over
        the sampling interval for ``"increment"`` output).
    f_s : ndarray, shape (n, 3)
        Measured specific force in S [m/s^2] (idem).
    omega_true_s, f_true_s : ndarray, shape (n, 3)
        The same without any sensor error.
    """

    k: NDArray[np.int64]
    t_s: FloatArray
    omega_is_s: FloatArray
    f_s: FloatArray
    omega_true_s: FloatArray
    f_true_s: FloatArray


class ImuSimulator:
    """Stateful, chunk-invariant IMU sample generator.

    Parameters
    ----------
    truth : SensorTruth
    errors : ImuErrorModel
    noise : NoiseModel
    rate_hz : float
        Output rate [Hz], ``dt_s = 1 / rate_hz``.
    output : {"increment", "rate"}
    seed : int or numpy.random.SeedSequence
        Seed of the noise stream (white noise, Gauss-Markov).
    epoch_s : float
        Stamp of the scenario start (sample index 0) [s].
    rrw_seed : int or numpy.random.SeedSequence, optional
        Seed of the rate-random-walk stream (used only when that noise is on).
    truth_memo : dict, optional
        Error-free means (or rates) by ``(first k, n)`` of a chunk, shared by simulators of
        the same truth (body, table, rate, output kind: a campaign cell's runs, which differ
        in the unit and the noise only): each chunk's truth is computed once, filled in by
        whichever simulator meets it first. The arrays are shared, never written.

    Notes
    -----
    :meth:`next` returns samples ``k = 1, 2, ...`` in order; concatenating the chunks of any
    chunking gives bit-identical arrays.
    """

    def __init__(self, truth: SensorTruth, errors: ImuErrorModel, noise: NoiseModel,
                 rate_hz: float, output: str = "increment",
                 seed: int | np.random.SeedSequence = 0, epoch_s: float = 0.0,
                 rrw_seed: int | np.random.SeedSequence | None = None,
                 truth_memo: dict[tuple[int, int], tuple[FloatArray, FloatArray]] | None = None
                 ) -> None:
        if output not in OUTPUTS:
            raise ValueError(f"unknown IMU output {output!r}; allowed: {', '.join(OUTPUTS)}")
        if not rate_hz > 0.0:
            raise ValueError("rate_hz must be > 0")
        self.truth = truth
        self.errors = errors
        self.noise = noise
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.output = output
        self.epoch_s = float(epoch_s)
        self.k = 0
        self._memo = truth_memo
        nz = noise
        self._white = np.array([nz.gyro_arw_rpss] * 3 + [nz.accel_vrw_mpsss] * 3)
        self._white = self._white / np.sqrt(self.dt_s)
        sig = np.array([nz.gyro_gm_sigma_rps] * 3 + [nz.accel_gm_sigma_mps2] * 3)
        tau = np.array([nz.gyro_gm_tau_s] * 3 + [nz.accel_gm_tau_s] * 3)
        on = (sig > 0.0) & (tau > 0.0)
        self._phi = np.where(on, np.exp(-self.dt_s / np.where(on, tau, 1.0)), 0.0)
        self._q = np.where(on, sig * np.sqrt(1.0 - self._phi**2), 0.0)
        self._noise_on = nz.white_gm_enabled
        self._rrw_on = nz.rrw_enabled
        self._rrw = np.array([nz.gyro_rrw_rpsps] * 3 + [nz.accel_rrw_mps2ps] * 3)
        self._rrw = self._rrw * np.sqrt(self.dt_s)
        self._rrw_state = np.zeros(6)
        if rrw_seed is None:  # a stream of its own, derived from the noise seed
            rrw_seed = (run_seed_sequences(int(seed))["rrw"]
                        if not isinstance(seed, np.random.SeedSequence)
                        else np.random.SeedSequence(seed.entropy,
                                                    spawn_key=(*seed.spawn_key, 1)))
        self._rrw_stream = normals.pcg64_state(np.random.default_rng(rrw_seed))
        self._bias6 = np.concatenate([errors.gyro_bias_rps, errors.accel_bias_mps2])
        self._K6 = np.ascontiguousarray(np.concatenate([errors.gyro_matrix, errors.accel_matrix]))
        self._gm_state = np.zeros(6)
        rng = np.random.default_rng(seed)
        if self._noise_on:
            self._gm_state = np.where(on, sig, 0.0) * rng.standard_normal(6)
        # the rest of the noise stream is drawn inside the kernel, from this state on
        self._stream = normals.pcg64_state(rng)

    def stamp(self, k: ArrayLike) -> FloatArray:
        """Stamps ``epoch_s + k * dt_s`` [s] of sample indices ``k``."""
        return self.epoch_s + np.asarray(k, dtype=np.int64) * self.dt_s

    def next(self, n: int) -> ImuSamples:
        """Generate the next ``n`` samples.

        Parameters
        ----------
        n : int
            Number of samples (>= 0).

        Returns
        -------
        ImuSamples
        """
        key = (self.k, n)
        k = np.arange(self.k + 1, self.k + 1 + n, dtype=np.int64)
        self.k += n
        tb = k * self.dt_s
        known = None if self._memo is None else self._memo.get(key)
        if known is not None:
            w_true, f_true = known
        else:
            w_true = np.empty((n, 3))
            f_true = np.empty((n, 3))
            for s in range(0, n, _BLOCK):
                sl = slice(s, min(n, s + _BLOCK))
                if self.output == "increment":
                    ta = (k[sl] - 1) * self.dt_s
                    w_true[sl], f_true[sl] = self.truth.mean(ta, tb[sl])
                else:
                    w_true[sl], f_true[sl] = self.truth.at(tb[sl])
            if self._memo is not None:
                self._memo[key] = (w_true, f_true)
        w, f = _measure(w_true, f_true, self._bias6, self._K6, self._stream, self._white,
                        self._phi, self._q, self._gm_state, self._noise_on, self._rrw_stream,
                        self._rrw, self._rrw_state, self._rrw_on)
        return ImuSamples(k=k, t_s=self.epoch_s + tb, omega_is_s=w, f_s=f,
                          omega_true_s=w_true, f_true_s=f_true)

    def samples_until(self, t_end_s: float) -> ImuSamples:
        """Generate every sample stamped at or before ``t_end_s`` (an absolute stamp [s])."""
        k_end = int(np.floor((t_end_s - self.epoch_s) * self.rate_hz))
        while float(self.stamp(k_end + 1)) <= t_end_s:
            k_end += 1
        while k_end > 0 and float(self.stamp(k_end)) > t_end_s:
            k_end -= 1
        return self.next(max(0, k_end - self.k))
