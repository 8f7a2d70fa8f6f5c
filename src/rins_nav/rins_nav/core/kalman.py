"""Alignment and the error-state Kalman filter of the streaming navigation core.

The filter runs inside :class:`rins_nav.core.stream.StreamNavigator` (``nav.filter: ekf``),
so ``rins sim``, bag re-navigation and the live node run the same filter on the same samples.

Error state (``nav.filter_states``)
-----------------------------------
==========  =====  ==============================================================  ===========
block       index  meaning                                                         unit
==========  =====  ==============================================================  ===========
``psi``     0-2    attitude error about N: ``C_nb,est = exp([psi x]) C_nb,true``   rad
``dv``      3-5    velocity error ``v_est - v_true``, NED                          m/s
``dr``      6-8    position error, NED offset of the estimate from the truth       m
``b_g``     9-11   gyro bias left in the compensated samples, sensor axes          rad/s
``b_a``     12-14  accelerometer bias left, sensor axes                            m/s^2
``k_g``     15-17  gyro scale-factor error left, sensor axes (21 states)           1
``k_a``     18-20  accelerometer scale-factor error left, sensor axes (21 states)  1
==========  =====  ==============================================================  ===========

The conventions are those of :mod:`rins_nav.core.nav_errors`, so the filter's navigation
states are directly comparable with the errors of a run. The sensor errors are in the sensor
frame S, where they are constant: on a turntable ``C_ns`` turns, which is what makes them
observable (self-calibration).

Dynamics (``psi`` model, NED; ``omega_in = omega_ie + omega_en``)::

    psi' = -omega_in x psi - d(omega_in) + C_ns (b_g + k_g * omega_is_s)
    dv'  = -f_n x psi + C_ns (b_a + k_a * f_s) - (2 omega_ie + omega_en) x dv
           - (2 d(omega_ie) + d(omega_en)) x v + d(g)
    dr'  = dv

with ``d(omega_ie)``, ``d(omega_en)`` the changes of the rates with the velocity and position
errors and ``d(g)_D = 2 g / R dr_D`` (the gravity gradient: an unstable vertical channel).
The sensor errors are random walks (rate random walk, plus ``2 sigma^2 / tau`` for a
Gauss-Markov bias instability). The covariance is propagated at ``nav.filter_propagation_hz``
with ``Phi = I + F dt + (F dt)^2 / 2`` from the mean of ``C_ns``, ``C_ns f_s`` and
``C_ns omega_is_s`` over the samples of each step (the navigator's own attitudes), and the
trapezoidal ``Q_d``. ``nav.vertical_channel: fixed`` holds the down velocity and height,
so their error states are held at zero.

Updates at ``nav.filter_rate_hz`` (Joseph form), then closed-loop feedback: the navigation
errors are removed from the navigator (:meth:`Navigator.correct`), the sensor errors are
added to the compensation applied to every later sample, and the state is reset to zero.

* zero velocity: ``z = v_est``, ``H = [0 I 0 ...]`` (``nav.zupt``);
* position fix: ``z = `` NED offset of the estimate from the fix, ``H = [0 0 I ...]``;
* body velocity: ``z = C_bn,est v_est - v_b,meas``,
  ``H = [C_bn [v x], C_bn, 0 ...]``.

Alignment (``nav.align_s > 0``), ``nav.align_method``:

* ``inertial`` (default): the apparent gravity traced in the inertial frame over the window
  (:class:`_InertialAligner`): the gyros give the sensor's attitude against its own start
  ``C_s0s(t)`` (sway, table and Earth rate included), the accelerometers the integrated
  specific force in that frame, ``V_s0(t)``; in the start's navigation frame the integral
  of gravity turned by the Earth, ``V_n0(t)``, is closed form; the rotation between them
  (Wahba's problem over the window) gives the attitude. A base that sways at one place
  (a ship at the pier, an engine running, people boarding) only adds its bounded velocity
  changes, so it holds where the mean rates do not.
* ``analytic``: over the window the samples are turned into the body frame with the
  encoder (``C_bs`` at mid-interval; the table rate, from the encoder increments, taken
  out of the gyro) and averaged; the body attitude follows from the mean specific force
  and Earth rate (TRIAD: levelling from the accelerometers, heading by gyrocompassing). On
  a swaying base the sea's rates do not average out (their mean is the attitude change
  over the window divided by it).

Both have the errors of :func:`alignment_errors` to first order (the bound of
:func:`alignment_theory`): tilt ``-nabla_E / g``, ``nabla_N / g``; heading
``-eps_E / (omega_ie cos L) + nabla_E tan L / g`` of the sensor errors averaged in N over
the window (carouseling averages them: only their part along a rotation axis remains); the
inertial method also carries its gyros' drift to the end of the window (``5/8 eps_N T``
tilt, ``5/9 eps_D T`` heading). The filter then starts (fine alignment, with
zero-velocity updates for ``nav.fine_align_s`` when ``nav.zupt: align``) from the
covariance of those errors: the map of the sensor errors' prior plus the noise and sway
terms (:func:`alignment_noise_var`), with the cross-covariance to the sensor-error states
(the heading error and the east gyro bias are tied).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from rins_nav.core.mechanization import Navigator, NavStates, c_bs_from_encoder
from rins_sim.world import earth, frames
from rins_sim.world.imu_model import (
    DPH_TO_RPS,
    DPHPSH_TO_RPSPSS,
    DPSH_TO_RPSS,
    MPS2PSH_TO_MPS2PSS,
    MPSPH_TO_MPSSS,
    PPM,
)

FloatArray = NDArray[np.float64]

TRACK_KEEP = 64
"""Covariance-step ends remembered for late fixes (6.4 s at 10 Hz)."""
PSI, DV, DR, BG, BA, KG, KA = (slice(3 * i, 3 * i + 3) for i in range(7))


@dataclass(frozen=True)
class FilterConfig:
    """Everything the filter needs, frozen (built by :meth:`from_scenario`).

    Attributes
    ----------
    n_states : {15, 21}
    update_period_s : float
        Time between measurement epochs [s] (``1 / nav.filter_rate_hz``).
    substeps : int
        Covariance propagation steps per epoch.
    align_s, fine_align_s : float
        Coarse alignment time; zero-velocity window after it (``zupt: align``) [s].
    zupt : {"none", "align", "always"}
    zupt_sigma_mps, fix_sigma_m, velocity_sigma_mps : float
        Measurement noise (1-sigma) [m/s, m, m/s].
    fix_every, velocity_every : int
        Epochs between position fixes / body-velocity measurements (0 = none).
    fix_outage_s : tuple of float
        ``(start, end)`` without fixes [s]; ``(0, 0)`` = none.
    fix_source : {"sim", "topic"}
    q_psd : ndarray, shape (7,)
        Spectral densities per block (psi, dv, dr, b_g, b_a, k_g, k_a), SI units.
    p0_sigma : ndarray, shape (n_states,)
        Initial standard deviations (SI); the alignment replaces the attitude ones.
    vertical_fixed : bool
        The navigator holds the down velocity and the height.
    omega_ie_rps : float
    align_method : {"inertial", "analytic"}
        The coarse alignment (``nav.align_method``).
    """

    n_states: int
    update_period_s: float
    substeps: int
    align_s: float
    fine_align_s: float
    zupt: str
    zupt_sigma_mps: float
    fix_every: int
    fix_sigma_m: float
    fix_outage_s: tuple[float, float]
    fix_source: str
    velocity_every: int
    velocity_sigma_mps: float
    q_psd: FloatArray
    p0_sigma: FloatArray
    vertical_fixed: bool
    omega_ie_rps: float
    align_method: str = "inertial"

    @classmethod
    def from_scenario(cls, scenario: Any, omega_ie_rps: float) -> FilterConfig:
        """The filter of a scenario's ``nav.filter*`` parameters (see docs/filter.md).

        ``nav.filter_noise: imu`` takes the sensor model from the ``imu`` section (the
        turn-on biases and their spreads as initial uncertainty, white noise, bias
        instability and rate random walk as process noise); ``parameters`` from
        ``nav.filter_*`` (a node on hardware, from the IMU's datasheet).
        """
        nv = scenario.nav
        n = int(nv.filter_states)
        if nv.filter_noise == "imu":
            im = scenario.imu
            bg = _rss(im.gyro_bias_dph, im.gyro_bias_sigma_dph) * DPH_TO_RPS
            ba = _rss(im.accel_bias_mps2, im.accel_bias_sigma_mps2)
            kg = _rss(im.gyro_scale_factor_ppm, im.gyro_scale_factor_sigma_ppm) * PPM
            ka = _rss(im.accel_scale_factor_ppm, im.accel_scale_factor_sigma_ppm) * PPM
            arw, vrw = im.gyro_arw_dpsh, im.accel_vrw_mpsph
            q_bg = (im.gyro_rrw_dphpsh * DPHPSH_TO_RPSPSS) ** 2 + _gm_psd(
                im.gyro_bias_instability_dph * DPH_TO_RPS, im.gyro_bias_corr_time_s)
            q_ba = (im.accel_rrw_mps2psh * MPS2PSH_TO_MPS2PSS) ** 2 + _gm_psd(
                im.accel_bias_instability_mps2, im.accel_bias_corr_time_s)
        else:
            bg = np.full(3, nv.filter_gyro_bias_sigma_dph * DPH_TO_RPS)
            ba = np.full(3, nv.filter_accel_bias_sigma_mps2)
            kg = np.full(3, nv.filter_gyro_scale_factor_sigma_ppm * PPM)
            ka = np.full(3, nv.filter_accel_scale_factor_sigma_ppm * PPM)
            arw, vrw = nv.filter_gyro_arw_dpsh, nv.filter_accel_vrw_mpsph
            q_bg = (nv.filter_gyro_rrw_dphpsh * DPHPSH_TO_RPSPSS) ** 2
            q_ba = (nv.filter_accel_rrw_mps2psh * MPS2PSH_TO_MPS2PSS) ** 2
        # a floor keeps the covariance positive where a model term is zero
        q = np.array([max((arw * DPSH_TO_RPSS) ** 2, 1e-20),
                      max((vrw * MPSPH_TO_MPSSS) ** 2, 1e-16), 0.0,
                      max(q_bg, 1e-26), max(q_ba, 1e-20), 1e-24, 1e-24])
        att = np.deg2rad(np.array(nv.filter_attitude_sigma_deg, dtype=float))
        p0 = np.concatenate([att, np.full(3, nv.filter_velocity_sigma_mps),
                             np.full(3, nv.filter_position_sigma_m),
                             np.maximum(bg, 1e-3 * DPH_TO_RPS), np.maximum(ba, 1e-6),
                             np.maximum(kg, 1e-6), np.maximum(ka, 1e-6)])
        rate = nv.filter_rate_hz
        return cls(
            n_states=n, update_period_s=1.0 / rate,
            substeps=int(round(nv.filter_propagation_hz / rate)), align_s=float(nv.align_s),
            fine_align_s=float(nv.fine_align_s), zupt=nv.zupt,
            zupt_sigma_mps=float(nv.zupt_sigma_mps),
            fix_every=int(round(rate / nv.fix_rate_hz)) if nv.fix_rate_hz > 0.0 else 0,
            fix_sigma_m=float(nv.fix_sigma_m),
            fix_outage_s=(float(nv.fix_outage_s[0]), float(nv.fix_outage_s[1])),
            fix_source=nv.fix_source,
            velocity_every=(int(round(rate / nv.velocity_aiding_rate_hz))
                            if nv.velocity_aiding_rate_hz > 0.0 else 0),
            velocity_sigma_mps=float(nv.velocity_aiding_sigma_mps), q_psd=q,
            p0_sigma=p0[:n], vertical_fixed=nv.vertical_channel == "fixed",
            omega_ie_rps=float(omega_ie_rps), align_method=nv.align_method)


def _rss(value: Any, sigma: Any) -> FloatArray:
    """Per-axis uncertainty of a value known only through its nominal and spread."""
    return np.hypot(np.asarray(value, dtype=float), np.asarray(sigma, dtype=float))


def _gm_psd(sigma: float, tau_s: float) -> float:
    """Driving spectral density of a Gauss-Markov process ``2 sigma^2 / tau`` (0 if off)."""
    return 2.0 * sigma * sigma / tau_s if sigma > 0.0 and tau_s > 0.0 else 0.0


@dataclass(frozen=True)
class Aiding:
    """Where the measurements come from, per epoch (None = no measurement then).

    Attributes
    ----------
    fix : callable or None
        ``fix(e, t_rel_s) -> [fix, ...]``: the fixes to use at epoch ``e`` (none, one, or
        several that arrived late), each ``(lat_rad, lon_rad, h_m)`` (taken at ``t_rel_s``)
        or ``(lat_rad, lon_rad, h_m, t_fix_s)`` (taken at ``t_fix_s``), or None.
    velocity : callable or None
        ``velocity(e, t_rel_s) -> v_b`` [m/s], shape (3,), or None.
    """

    @classmethod
    def simulated(cls, cfg: FilterConfig, world: Any, seed: int, run: int = -1) -> Aiding:
        """The simulated sources of a scenario's world (:mod:`rins_sim.world.aiding`).

        Their noise is seeded from ``imu.seed`` and ``imu.run``.
        """
        from rins_sim.world.aiding import FixSensor, VelocitySensor, seed_key

        key = seed_key(seed, run)

        fix = vel = None
        if cfg.fix_every and cfg.fix_source == "sim":
            def position_true(t_s: float) -> tuple[float, float, float]:
                tr = world.truth(np.array([t_s]))
                return float(tr.lat_rad[0]), float(tr.lon_rad[0]), float(tr.h_m[0])

            sensor = FixSensor(position_true, cfg.fix_sigma_m, key)

            def fix(e: int, t_s: float) -> list[tuple[float, ...]]:
                return [sensor.at(e, t_s)]
        if cfg.velocity_every:
            def velocity_true(t_s: float) -> FloatArray:
                tr = world.truth(np.array([t_s]))
                return tr.C_nb[0].T @ tr.v_n[0]

            vel = VelocitySensor(velocity_true, cfg.velocity_sigma_mps, key).at
        return cls(fix=fix, velocity=vel)

    fix: Callable[[int, float], list[tuple[float, ...]]] | None = None
    velocity: Callable[[int, float], FloatArray | None] | None = None


# ---------------------------------------------------------------------------------------------
# coarse alignment


def triad(f_b: ArrayLike, omega_b: ArrayLike, lat_rad: float, omega_ie_rps: float
          ) -> FloatArray:
    """Body attitude from the mean specific force and Earth rate in the body frame.

    Parameters
    ----------
    f_b : array_like, shape (3,)
        Mean specific force, body axes [m/s^2] (about ``C_bn [0, 0, -g]`` at rest).
    omega_b : array_like, shape (3,)
        Mean angular rate, body axes [rad/s] (the Earth rate at rest).
    lat_rad : float
        Latitude [rad].
    omega_ie_rps : float
        Earth rate [rad/s].

    Returns
    -------
    ndarray, shape (3, 3)
        ``C_nb``: levelled exactly from ``f_b``, heading from the horizontal part of
        ``omega_b``.
    """
    f_b = np.asarray(f_b, dtype=float)
    w_b = np.asarray(omega_b, dtype=float)
    f_n = np.array([0.0, 0.0, -1.0])
    w_n = np.array([math.cos(lat_rad), 0.0, -math.sin(lat_rad)]) * omega_ie_rps

    def basis(f: FloatArray, w: FloatArray) -> FloatArray:
        u1 = f / np.linalg.norm(f)
        u2 = np.cross(f, w)
        u2 /= np.linalg.norm(u2)
        return np.stack([u1, u2, np.cross(u1, u2)], axis=1)

    return basis(f_n, w_n) @ basis(f_b, w_b).T


def alignment_theory(C_nb: ArrayLike, C_bs: ArrayLike, gyro_bias_s_rps: ArrayLike,
                     lat_rad: float, omega_ie_rps: float, *,
                     accel_bias_s_mps2: ArrayLike | None = None, g_mps2: float = 9.80665,
                     window_s: float = 0.0) -> float:
    """Heading error of a coarse alignment from constant sensor errors [rad]: the bound.

    The bias seen in N is the mean of ``C_nb C_bs b`` over the alignment (the carouseling
    average: ``b`` itself for a fixed IMU, its part along the rotation axis for whole turns
    about one axis). The gyrocompass takes north from the horizontal rate
    ``(omega_ie cos L + eps_N, eps_E)``, so the heading error is
    ``-atan2(eps_E, omega_ie cos L + eps_N)``, about ``-eps_E / (omega_ie cos L)`` for a small
    bias; an accelerometer bias tilts the vertical by ``psi_N = -nabla_E / g``, through which
    the vertical Earth rate adds ``+nabla_E tan L / g``; the inertial-frame method
    (``window_s`` its window ``T``) also carries the vertical gyro bias's drift from the
    epoch its fit represents to the end, ``+5/9 eps_D T``:

    ``psi_D = -atan2(eps_E, omega_ie cos L + eps_N) + nabla_E tan L / g + 5/9 eps_D T``.

    Parameters
    ----------
    C_nb : array_like, shape (3, 3)
        True body attitude.
    C_bs : array_like, shape (n, 3, 3)
        Sensor-to-body DCM at the alignment's samples (evenly spaced).
    gyro_bias_s_rps : array_like, shape (3,)
        Gyro bias, sensor axes [rad/s] (on a turning table, the scale factors and
        misalignments times the table rate too).
    lat_rad, omega_ie_rps : float
    accel_bias_s_mps2 : array_like, shape (3,), optional
        Accelerometer bias, sensor axes [m/s^2].
    g_mps2 : float
        Gravity [m/s^2].
    window_s : float
        The window of an inertial-frame alignment [s]; 0 for the analytic method.

    Returns
    -------
    float
        The heading (down) component of the attitude error ``psi`` [rad].
    """
    C = np.asarray(C_nb, dtype=float)
    M = C @ np.mean(np.asarray(C_bs, dtype=float), axis=0)
    eps_n = M @ np.asarray(gyro_bias_s_rps, dtype=float)
    out = float(-math.atan2(eps_n[1], omega_ie_rps * math.cos(lat_rad) + eps_n[0]))
    if accel_bias_s_mps2 is not None:
        out += float((M @ np.asarray(accel_bias_s_mps2, dtype=float))[1]) * math.tan(
            lat_rad) / g_mps2
    return out + INERTIAL_HEADING_DRIFT * window_s * float(eps_n[2])


INERTIAL_GYRO_NOISE = 1.14
"""Heading noise of the inertial-frame fit in units of ``ARW / (omega_ie cos L sqrt(T))``
(the least-squares fit of the window's apparent gravity with uniform weights; 1.0 for the
mean rate of the analytic method)."""
INERTIAL_VEL_NOISE = 3.91
"""Heading noise of the fit from the accelerometers' white noise, in units of
``VRW / (g omega_ie cos L T^1.5)``."""
SWAY_CORRELATION_S = 10.0
"""Correlation time assumed for the base's velocity changes over the window [s] (a ship's
sway and heave periods are 5-15 s)."""


HEADING_LINEAR_RAD = math.radians(20.0)
"""A coarse heading sigma above this is no north found: the linear error map does not hold."""
HEADING_UNKNOWN_RAD = 0.5
"""The heading sigma the filter then starts from [rad] (29 deg)."""
INERTIAL_TILT_DRIFT = 5.0 / 8.0
"""Tilt about N at the end of an inertial-frame window per unit north gyro bias and unit
window length (measured noise-free, the same at 60 and 120 s: ``psi_N = 5/8 eps_N T``)."""
INERTIAL_HEADING_DRIFT = 5.0 / 9.0
"""Heading at the end of an inertial-frame window per unit vertical gyro bias and window
length (``psi_D = 5/9 eps_D T``)."""


def alignment_errors(M: FloatArray, Mw: FloatArray, Mf: FloatArray, lat_rad: float,
                     g_mps2: float, omega_ie_rps: float, n_states: int,
                     drift_s: float = 0.0) -> FloatArray:
    """First-order attitude errors of a coarse alignment per unit sensor error.

    Levelling takes the vertical from the mean specific force, so an accelerometer bias
    ``nabla`` (in N) tilts the attitude by ``psi_N = -nabla_E / g``, ``psi_E = nabla_N / g``;
    gyrocompassing takes north from the horizontal Earth rate, so an east gyro bias
    ``eps_E`` and the vertical Earth rate seen through the north tilt turn the heading by
    ``psi_D = -eps_E / (omega_ie cos L) - psi_N tan L``. The analytic and the inertial-frame
    method share these errors to first order (the same information: gravity, and the
    Earth's turn). The inertial-frame method also carries the gyros' drift from the epoch
    its fit represents to the end of the window (``drift_s`` = the window ``T``): a vertical
    bias turns the heading by :data:`INERTIAL_HEADING_DRIFT` ``eps_D T`` (the east bias's
    drift is taken into the heading's ``eps_E`` term; the north bias's tilt,
    :data:`INERTIAL_TILT_DRIFT` ``eps_N T``, is estimated from the fit's residual and taken
    out, :meth:`_InertialAligner.fit`).

    Parameters
    ----------
    M, Mw, Mf : ndarray, shape (3, 3)
        Means over the window of ``C_ns``, ``C_ns diag(omega_is_s)``, ``C_ns diag(f_s)``:
        a bias ``b`` in S is ``M b`` in N (the carouseling average), a scale-factor error
        ``k`` of the gyros ``Mw k``, of the accelerometers ``Mf k``.
    lat_rad, g_mps2, omega_ie_rps : float
    n_states : int
        The filter's states (15: biases; 21: and scale factors).
    drift_s : float
        The window of an inertial-frame alignment [s] (0 for the analytic method).

    Returns
    -------
    ndarray, shape (3, n_states)
        ``psi = J x`` for the error state ``x`` (its navigation part 0).
    """
    cl = max(math.cos(lat_rad), 1e-3)
    E_g = np.zeros((3, 3))
    if omega_ie_rps > 0.0:
        E_g[2, 1] = -1.0 / (omega_ie_rps * cl)
    E_a = np.zeros((3, 3))
    E_a[0, 1] = -1.0 / g_mps2
    E_a[1, 0] = 1.0 / g_mps2
    E_a[2, 1] = math.tan(lat_rad) / g_mps2
    E_g[2, 2] = INERTIAL_HEADING_DRIFT * drift_s
    J = np.zeros((3, n_states))
    J[:, BG] = E_g @ M
    J[:, BA] = E_a @ M
    if n_states >= 21:
        J[:, KG] = E_g @ Mw
        J[:, KA] = E_a @ Mf
    return J


def alignment_noise_var(cfg: FilterConfig, lat_rad: float, g_mps2: float,
                        omega_ie_rps: float, T_s: float, sway_mps: float,
                        k_gyro: float, k_vel: float, walk: float = 1.0) -> FloatArray:
    """Variance of the attitude errors of a coarse alignment from noise and sway [rad^2].

    Gyro white noise ``N`` (``nav.filter``'s angle random walk) leaves the heading off by
    ``k_gyro N / (omega_ie cos L sqrt(T))`` and, integrated over the window (``walk`` 1: the
    inertial-frame method), the attitude at its end off by a random walk ``N sqrt(T)``;
    accelerometer white noise (``VRW``) tilts it by ``2.1 VRW / (g sqrt(T))`` and turns the
    heading by ``k_vel VRW / (g omega_ie cos L T^1.5)``; a base whose horizontal velocity
    changes by ``sway_mps`` RMS (the fit's residual) adds ``17.9 s / (g omega_ie cos L T^2
    sqrt(T / tau))`` to the heading and ``6.9 s / (g T sqrt(T / tau))`` to the tilt (least
    squares of the regressors ``t`` and ``t^2 / 2``, ``T / tau`` independent samples, ``tau`` =
    :data:`SWAY_CORRELATION_S`).
    Returns ``[tilt_N, tilt_E, heading]`` variances (each at least ``1e-12``).
    """
    N = math.sqrt(float(cfg.q_psd[0]))
    vrw = math.sqrt(float(cfg.q_psd[1]))
    wc = max(omega_ie_rps * math.cos(lat_rad), 1e-12)
    T = max(T_s, 1e-6)
    m = max(T / SWAY_CORRELATION_S, 1.0)
    tilt = ((2.1 * vrw / (g_mps2 * math.sqrt(T))) ** 2 + walk * (1.1 * N * math.sqrt(T)) ** 2
            + (6.9 * sway_mps / (g_mps2 * T * math.sqrt(m))) ** 2
            # the north bias taken out (inertial): the noise of its estimate, times 5/8 T
            + walk * ((2.44 * vrw / (g_mps2 * math.sqrt(T))) ** 2 + (0.71 * N * math.sqrt(T)) ** 2
                      + (11.2 * sway_mps / (g_mps2 * T * math.sqrt(m))) ** 2))
    head = ((k_gyro * N / (wc * math.sqrt(T))) ** 2 + walk * (N * math.sqrt(T)) ** 2
            + (k_vel * vrw / (g_mps2 * wc * T ** 1.5)) ** 2
            + (17.9 * sway_mps / (g_mps2 * wc * T * T * math.sqrt(m))) ** 2)
    return np.maximum(np.array([tilt, tilt, head]), 1e-12)


class _Aligner:
    """Body-frame sums of the specific force and angular rate over the alignment."""

    def __init__(self, axes: FloatArray) -> None:
        self.axes = axes
        self.n_axes = int(axes.shape[0])
        self.sum_f = np.zeros(3)
        self.sum_w = np.zeros(3)
        self.time_s = 0.0
        self.t_last = 0.0
        self.c_sum = np.zeros((3, 3))
        self.cw_sum = np.zeros((3, 3))
        self.cf_sum = np.zeros((3, 3))

    def add(self, t: FloatArray, w: FloatArray, f: FloatArray, ang: FloatArray | None,
            ang_before: FloatArray) -> None:
        """Add samples (rates, sensor axes) with the encoder angles at them and before them."""
        h = np.diff(t, prepend=self.t_last)
        self.t_last = float(t[-1])
        if self.n_axes and ang is not None:
            prev = np.vstack([ang_before[None], ang[:-1]])
            c_a = c_bs_from_encoder(self.axes, prev)
            c_b = c_bs_from_encoder(self.axes, ang)
            c_m = c_bs_from_encoder(self.axes, 0.5 * (prev + ang))
            # the table's own rate in S over each interval, from the encoder increments
            w_table = frames.dcm_to_rotvec(np.swapaxes(c_a, -1, -2) @ c_b) / h[:, None]
            w_b = np.einsum("nij,nj->ni", c_m, w - w_table)
            f_b = np.einsum("nij,nj->ni", c_m, f)
        else:
            w_b, f_b = w, f
        # sequential sums (cumsum adds in order), so the result does not depend on how the
        # samples were split into calls
        self.sum_w = np.cumsum(np.vstack([self.sum_w, w_b * h[:, None]]), axis=0)[-1]
        self.sum_f = np.cumsum(np.vstack([self.sum_f, f_b * h[:, None]]), axis=0)[-1]
        self.time_s = float(np.cumsum(np.concatenate([[self.time_s], h]))[-1])
        # what the sensor errors' effect depends on (the covariance; not the attitude)
        c = (c_m if self.n_axes and ang is not None
             else np.broadcast_to(np.eye(3), (t.shape[0], 3, 3)))
        self.c_sum += np.einsum("nij,n->ij", c, h)
        self.cw_sum += np.einsum("nij,nj,n->ij", c, w, h)
        self.cf_sum += np.einsum("nij,nj,n->ij", c, f, h)

    def means(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Means over the window of ``C_bs``, ``C_bs diag(omega_is_s)``, ``C_bs diag(f_s)``."""
        T = max(self.time_s, 1e-9)
        return self.c_sum / T, self.cw_sum / T, self.cf_sum / T

    def attitude(self, lat_rad: float, omega_ie_rps: float) -> FloatArray:
        return triad(self.sum_f / self.time_s, self.sum_w / self.time_s, lat_rad, omega_ie_rps)


class _InertialAligner:
    """Coarse alignment in the inertial frame: the apparent gravity traced over the window.

    The sensor frame at the start, ``s0``, and the navigation frame at the start, ``n0``,
    are both fixed in inertial space. The gyros (which measure the rate against inertial
    space, table and sway included) give ``C_s0s(t)`` by integration; the accelerometers'
    specific force taken into ``s0`` and integrated is ``V_s0(t) = int C_s0s f_s dt``. In
    ``n0`` the specific force of a body held at a place on the turning Earth is gravity
    turned about the polar axis, ``f_n0(t) = R(u, omega_ie t) [0, 0, -g]``, ``u = [cos L, 0,
    -sin L]``, whose integral ``V_n0(t)`` is closed form. The two differ by the base's
    velocity change (sway, heave, people boarding: bounded, with zero mean at a fixed
    place), so ``C_n0s0`` is the rotation that best maps the ``V_s0(t_j)`` onto the
    ``V_n0(t_j)`` over the window (Wahba's problem, solved by SVD), and the attitude at the
    end is ``C_ns(T) = R(u, omega_ie T)^T C_n0s0 C_s0s(T)``.

    The integration is sequential, sample by sample in Python floats (quaternion, rotation
    compensation of the velocity increment), so the result does not depend on how the
    samples were grouped into calls. Instantaneous samples (``rate`` output) are integrated
    with the trapezoid rule, mean samples (``increment`` output) as the means they are.
    """

    KEEP_S = 0.05
    """Spacing of the ``V_s0(t_j)`` kept for the fit [s]."""

    def __init__(self, instantaneous: bool) -> None:
        self.instantaneous = instantaneous
        self.q = [1.0, 0.0, 0.0, 0.0]  # C_s0s as a quaternion (w, x, y, z)
        self.v = [0.0, 0.0, 0.0]
        self.t_last = 0.0
        self.prev: tuple[list[float], list[float]] | None = None
        self.inc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # the last interval's dtheta, dv
        self.t_keep: list[float] = []
        self.v_keep: list[tuple[float, float, float]] = []
        self.c_sum = np.zeros((3, 3))  # time integrals of C_s0s (the biases' average), of
        self.cw_sum = np.zeros((3, 3))  # C_s0s diag(omega_is_s) and C_s0s diag(f_s) (the
        self.cf_sum = np.zeros((3, 3))  # scale factors'), from the kept samples
        self.c_last_t = 0.0
        self.time_s = 0.0
        self.angles_end: FloatArray | None = None
        self.eps_n_rps = 0.0  # the north gyro bias the fit's residual shows

    def add(self, t: FloatArray, w: FloatArray, f: FloatArray, ang: FloatArray | None,
            ang_before: FloatArray) -> None:
        """Add samples (rates [rad/s], specific force [m/s^2], sensor axes)."""
        q0, q1, q2, q3 = self.q
        vx, vy, vz = self.v
        t_last = self.t_last
        prev = self.prev
        inc = self.inc
        t_next = (self.t_keep[-1] + self.KEEP_S) if self.t_keep else self.KEEP_S
        for tk, wk, fk in zip(t.tolist(), w.tolist(), f.tolist(), strict=True):
            h = tk - t_last
            if self.instantaneous and prev is not None:
                wx = 0.5 * (prev[0][0] + wk[0]) * h
                wy = 0.5 * (prev[0][1] + wk[1]) * h
                wz = 0.5 * (prev[0][2] + wk[2]) * h
                fx = 0.5 * (prev[1][0] + fk[0]) * h
                fy = 0.5 * (prev[1][1] + fk[1]) * h
                fz = 0.5 * (prev[1][2] + fk[2]) * h
            else:
                wx, wy, wz = wk[0] * h, wk[1] * h, wk[2] * h
                fx, fy, fz = fk[0] * h, fk[1] * h, fk[2] * h
            prev = (wk, fk)
            # velocity increment in s0: rotation-compensated (dv + 1/2 dtheta x dv) and sculling
            # (1/12 (dtheta_prev x dv + dv_prev x dtheta)), by C_s0s at the interval's start
            a1, a2, a3, b1, b2, b3 = inc
            dx = fx + 0.5 * (wy * fz - wz * fy) + (a2 * fz - a3 * fy + b2 * wz - b3 * wy) / 12.0
            dy = fy + 0.5 * (wz * fx - wx * fz) + (a3 * fx - a1 * fz + b3 * wx - b1 * wz) / 12.0
            dz = fz + 0.5 * (wx * fy - wy * fx) + (a1 * fy - a2 * fx + b1 * wy - b2 * wx) / 12.0
            inc = (wx, wy, wz, fx, fy, fz)
            # coning: the rotation vector of the interval, dtheta + 1/12 dtheta_prev x dtheta
            wx, wy, wz = (wx + (a2 * wz - a3 * wy) / 12.0, wy + (a3 * wx - a1 * wz) / 12.0,
                          wz + (a1 * wy - a2 * wx) / 12.0)
            r = _quat_rotate(q0, q1, q2, q3, dx, dy, dz)
            vx += r[0]
            vy += r[1]
            vz += r[2]
            # attitude: q <- q (x) exp(phi / 2)
            a = math.sqrt(wx * wx + wy * wy + wz * wz)
            if a > 1e-8:
                c, sn = math.cos(0.5 * a), math.sin(0.5 * a) / a
            else:
                c, sn = 1.0 - a * a / 8.0, 0.5 - a * a / 48.0
            p0, p1, p2, p3 = c, wx * sn, wy * sn, wz * sn
            q0, q1, q2, q3 = (q0 * p0 - q1 * p1 - q2 * p2 - q3 * p3,
                              q0 * p1 + q1 * p0 + q2 * p3 - q3 * p2,
                              q0 * p2 - q1 * p3 + q2 * p0 + q3 * p1,
                              q0 * p3 + q1 * p2 - q2 * p1 + q3 * p0)
            t_last = tk
            if tk >= t_next - 1e-9:
                n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
                q0, q1, q2, q3 = q0 / n, q1 / n, q2 / n, q3 / n
                self.t_keep.append(tk)
                self.v_keep.append((vx, vy, vz))
                C = frames.quat_to_dcm(np.array([q0, q1, q2, q3]))
                dt_c = tk - self.c_last_t
                self.c_sum += C * dt_c
                self.cw_sum += C * (np.array(wk) * dt_c)
                self.cf_sum += C * (np.array(fk) * dt_c)
                self.c_last_t = tk
                t_next = tk + self.KEEP_S
        self.q = [q0, q1, q2, q3]
        self.v = [vx, vy, vz]
        self.t_last = t_last
        self.prev = prev
        self.inc = inc
        self.time_s = t_last
        if ang is not None and ang.shape[0]:
            self.angles_end = np.array(ang[-1], dtype=float)

    def fit(self, lat_rad: float, h_m: float, omega_ie_rps: float
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """The attitude at the end of the window and what its errors depend on.

        Returns
        -------
        C_ns : ndarray, shape (3, 3)
            At the end of the window.
        M, Mw, Mf : ndarray, shape (3, 3)
            Means over the window of ``C_ns``, ``C_ns diag(omega_is_s)`` and ``C_ns
            diag(f_s)`` (sensor errors into N: biases and scale factors).
        res : ndarray, shape (3,)
            RMS of the fit's residual per axis of N [m/s]: the base's velocity changes
            (sway, heave).
        """
        if self.t_keep and self.t_keep[-1] < self.t_last:
            self.t_keep.append(self.t_last)
            self.v_keep.append(tuple(self.v))
        t = np.array(self.t_keep)
        v_s0 = np.array(self.v_keep)
        g = float(earth.normal_gravity_mps2(lat_rad, h_m))
        u = np.array([math.cos(lat_rad), 0.0, -math.sin(lat_rad)])
        v_n0 = _earth_turn_integral(u, omega_ie_rps, t) @ np.array([0.0, 0.0, -g])
        B = v_n0.T @ v_s0
        U, _, Vt = np.linalg.svd(B)
        d = np.sign(np.linalg.det(U) * np.linalg.det(Vt))
        C_n0s0 = U @ np.diag([1.0, 1.0, d]) @ Vt
        res = v_n0 - v_s0 @ C_n0s0.T
        C_s0s = frames.quat_to_dcm(np.array(self.q))
        R_T = _earth_turn(u, omega_ie_rps, self.t_last)
        C_ns = R_T.T @ C_n0s0 @ C_s0s
        # A north gyro bias leaves an east residual growing as -g eps_N t^2 / 2 (no rotation
        # fits it) and tilts the end attitude by 5/8 eps_N T: estimated, and taken out.
        if t.shape[0] >= 3:
            A = np.stack([t, 0.5 * t * t], axis=1)
            coef = np.linalg.lstsq(A, res, rcond=None)[0]
            self.eps_n_rps = float(-coef[1, 1] / g)
            tilt = INERTIAL_TILT_DRIFT * self.t_last * self.eps_n_rps
            C_ns = frames.rotvec_to_dcm(np.array([-tilt, 0.0, 0.0])) @ C_ns
            res = res - A @ coef  # what is left is the base's own motion (sway, heave)
        span = max(self.c_last_t, 1e-9)
        return (C_ns, C_n0s0 @ (self.c_sum / span), C_n0s0 @ (self.cw_sum / span),
                C_n0s0 @ (self.cf_sum / span), np.sqrt(np.mean(res ** 2, axis=0)))


def _quat_rotate(q0: float, q1: float, q2: float, q3: float, x: float, y: float, z: float
                 ) -> tuple[float, float, float]:
    """``C(q) v`` of a unit quaternion (w, x, y, z) and a vector, in Python floats."""
    tx = 2.0 * (q2 * z - q3 * y)
    ty = 2.0 * (q3 * x - q1 * z)
    tz = 2.0 * (q1 * y - q2 * x)
    return (x + q0 * tx + (q2 * tz - q3 * ty), y + q0 * ty + (q3 * tx - q1 * tz),
            z + q0 * tz + (q1 * ty - q2 * tx))


def _earth_turn(u: FloatArray, omega: float, t: float) -> FloatArray:
    """``C_n0n(t)``: the navigation frame turned by the Earth about the polar axis ``u``."""
    K = frames.skew(u)
    a = omega * t
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K)


def _earth_turn_integral(u: FloatArray, omega: float, t: FloatArray) -> FloatArray:
    """``int_0^t C_n0n dt`` at each ``t``, shape (m, 3, 3) (closed form)."""
    K = frames.skew(u)
    t = np.asarray(t, dtype=float)
    if omega == 0.0:
        return t[:, None, None] * np.eye(3)
    a = omega * t
    return (t[:, None, None] * np.eye(3) + ((1.0 - np.cos(a)) / omega)[:, None, None] * K
            + (t - np.sin(a) / omega)[:, None, None] * (K @ K))


# ---------------------------------------------------------------------------------------------
# the filter


@dataclass
class FilterSummary:
    """What the filter did (counted), for the summary and the diagnostics."""

    epochs: int = 0
    zupt: int = 0
    fix: int = 0
    fix_dropped: int = 0
    velocity: int = 0
    aligned_at_s: float | None = None
    aligned_C_nb: FloatArray | None = None
    """The body attitude the coarse alignment gave (``nav.align_s``)."""
    aligned_P_psi: FloatArray | None = None
    """The covariance of its attitude error ``psi`` [rad^2], shape (3, 3)."""


class ErrorStateFilter:
    """Closed-loop error-state Kalman filter around a :class:`Navigator` (module docstring).

    Parameters
    ----------
    cfg : FilterConfig
    aiding : Aiding
    axes : ndarray, shape (m, 3)
        Table axes (empty for a CINS).
    instantaneous : bool
        The samples are values at their stamps (``imu.output: rate``), not interval means
        (the inertial-frame alignment integrates them by the trapezoid rule).
    """

    def __init__(self, cfg: FilterConfig, aiding: Aiding, axes: FloatArray,
                 instantaneous: bool = False) -> None:
        self.cfg = cfg
        self.aiding = aiding
        n = cfg.n_states
        self.n = n
        self.P = np.diag(cfg.p0_sigma ** 2)
        self.bias = np.zeros(12)  # b_g, b_a [SI], k_g, k_a [1]: the compensation
        self._aligner: _Aligner | _InertialAligner | None = None
        if cfg.align_s > 0.0:
            self._aligner = (_InertialAligner(instantaneous) if cfg.align_method == "inertial"
                             else _Aligner(axes))
        self._axes = axes
        self._hold_heading_until_s = -math.inf  # the heading kept out of the updates
        self._step_s = cfg.update_period_s / cfg.substeps
        self._sub = 0  # sub-steps closed so far
        self._buf: list[tuple[FloatArray, FloatArray, FloatArray]] = []
        self._t_step0 = 0.0  # start of the open sub-step [s]
        self._t_closed = 0.0  # stamp of the sample that closed the last sub-step [s]
        self.summary = FilterSummary()
        self._fixed_idx = [5, 8] if cfg.vertical_fixed else []
        self._q_diag = np.ascontiguousarray(np.repeat(cfg.q_psd, 3)[:n])
        # the solution at the recent step ends, for fixes that arrive after their epoch
        self._track: deque[tuple[float, float, float, float]] = deque(maxlen=TRACK_KEEP)
        self._zero_fixed()

    @property
    def aligning(self) -> bool:
        """Coarse alignment still running (the filter has not started)."""
        return self._aligner is not None

    def estimates(self) -> FloatArray:
        """The sensor-error compensation in use: b_g, b_a (and k_g, k_a), SI."""
        return self.bias[: self.n - 9].copy()

    def compensate(self, w: FloatArray, f: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Samples with the estimated sensor errors removed (rates [rad/s], [m/s^2])."""
        b = self.bias
        if not np.any(b):
            return w, f
        return (w - b[0:3]) / (1.0 + b[6:9]), (f - b[3:6]) / (1.0 + b[9:12])

    # -- the stream's entry ------------------------------------------------------------------
    def process(self, nav: Navigator, t: FloatArray, w: FloatArray, f: FloatArray,
                ang: FloatArray | None, rat: FloatArray | None
                ) -> tuple[NavStates, FloatArray, FloatArray, FloatArray]:
        """Navigate consecutive samples with the filter in the loop.

        The block is cut at the filter's step boundaries, so the result does not depend on
        how the samples were grouped into calls.

        Returns
        -------
        states : NavStates
            The solution at every sample (a posteriori at the update epochs).
        snap : ndarray of int, shape (n,)
            Index, in ``est`` and ``cov``, of the filter state in force after each sample.
        est : ndarray, shape (s, n_states - 9)
            Sensor-error estimates (the compensation, SI) of each filter state.
        cov : ndarray, shape (s, n_states, n_states)
            Covariance of the error states (SI) of each filter state.
        """
        n = t.shape[0]
        snap = np.empty(n, dtype=np.int64)
        ests = [self.estimates()]
        covs = [self.P.copy()]
        parts: list[NavStates] = []
        tol = 1e-9 * self._step_s
        S = self.cfg.substeps
        i = 0
        while i < n:
            # navigate up to the next update epoch in one call: the navigator and the
            # compensation change only there
            t_epoch = (self._sub // S + 1) * S * self._step_s
            j = int(np.searchsorted(t, t_epoch - tol, side="left"))
            end = j + 1 if j < n else n
            sl = slice(i, end)
            w_c, f_c = self.compensate(w[sl], f[sl])
            a_sl = None if ang is None else ang[sl]
            if self._aligner is not None:
                self._aligner.add(t[sl], w[sl], f[sl], a_sl, nav.angles_rad)
            if ang is None:
                st = nav.update_rates(t[sl], w_c, f_c)
            else:
                st = nav.update_rates(t[sl], w_c, f_c, a_sl, None if rat is None else rat[sl])
            # the covariance steps inside it
            a = 0
            m = end - i
            while a < m:
                jj = int(np.searchsorted(t[i:end], self._t_step0 + self._step_s - tol,
                                         side="left"))
                b = jj + 1 if jj < m else m
                if self._aligner is None:
                    self._buf.append((st.C_ns[a:b], w_c[a:b], f_c[a:b]))
                snap[i + a:i + b] = len(ests) - 1
                if jj < m:
                    self._close_step(nav, st, jj)
                    ests.append(self.estimates())
                    covs.append(self.P.copy())
                    snap[i + jj] = len(ests) - 1
                a = b
            parts.append(st)
            i = end
        return NavStates.concatenate(parts), snap, np.array(ests), np.array(covs)

    # -- steps and epochs --------------------------------------------------------------------
    def _close_step(self, nav: Navigator, st: NavStates, at: int) -> None:
        """Close the covariance step that ends at sample ``at`` of ``st``.

        At an epoch that is the last sample of ``st``, where the navigator's state is.
        """
        t_s = float(st.t_s[at])
        t_before = self._t_closed
        self._t_closed = t_s
        self._sub += 1
        self._t_step0 = self._sub * self._step_s
        epoch = self._sub % self.cfg.substeps == 0
        e = self._sub // self.cfg.substeps
        if self._aligner is not None:
            if epoch and t_s >= self.cfg.align_s - 1e-9:
                self._finish_alignment(nav, st, t_s)
            return
        self._propagate(st, at, t_s - t_before)
        self._track.append((t_s, float(st.lat_rad[at]), float(st.lon_rad[at]),
                            float(st.h_m[at])))
        if epoch:
            self._update(nav, st, e, t_s)

    def _finish_alignment(self, nav: Navigator, st: NavStates, t_s: float) -> None:
        """End of the coarse alignment: the attitude, and the covariance of its errors.

        The attitude errors of a coarse alignment are, to first order, fixed functions of
        the sensor errors averaged over the window in N (:func:`alignment_errors`: tilt
        from the accelerometers, heading from the east gyro bias and, through the tilt,
        the vertical Earth rate), plus the white noise of the window. The attitude block of
        ``P`` is that mapping of the sensor errors' prior, plus the noise, and its
        cross-covariance with the sensor-error states is set too: the heading error and the
        east gyro bias are then known to be tied, so the fine alignment does not take the
        zero horizontal Earth-rate residual that the coarse alignment left for knowledge of
        the heading.
        """
        al = self._aligner
        assert al is not None
        lat, _, h = nav.position
        om = self.cfg.omega_ie_rps
        g = float(earth.normal_gravity_mps2(lat, h))
        T = max(al.time_s, 1e-9)
        res_h = 0.0
        res_v = np.zeros(3)
        if isinstance(al, _InertialAligner):
            c_ns, M, Mw, Mf, res = al.fit(lat, h, om)
            c_bs = (c_bs_from_encoder(self._axes, nav.angles_rad) if self._axes.shape[0]
                    else np.eye(3))
            c_nb = c_ns @ c_bs.T
            res_h = float(np.hypot(res[0], res[1]))
            res_v = res
            method_noise = (INERTIAL_GYRO_NOISE, INERTIAL_VEL_NOISE, 1.0)
        else:
            c_nb = al.attitude(lat, om)
            M, Mw, Mf = (c_nb @ x for x in al.means())
            method_noise = (1.0, 0.0, 0.0)
        self._aligner = None
        nav.set_attitude(c_nb, np.zeros(3))
        _patch_last(st, nav)
        self.summary.aligned_at_s = t_s
        n = self.n
        J = alignment_errors(M, Mw, Mf, lat, g, om, n,
                             T if isinstance(al, _InertialAligner) else 0.0)
        P = self.P
        Ps = P[9:, 9:].copy()
        Js = J[:, 9:]
        P_psi = Js @ Ps @ Js.T + np.diag(alignment_noise_var(
            self.cfg, lat, g, om, T, res_h, *method_noise))
        P[PSI, :] = 0.0
        P[:, PSI] = 0.0
        P[PSI, PSI] = P_psi
        P[PSI, 9:] = Js @ Ps
        P[9:, PSI] = (Js @ Ps).T
        if P_psi[2, 2] > HEADING_LINEAR_RAD ** 2:
            # No north found (a gyro bias near the Earth rate): the first-order map is
            # meaningless there (the fine alignment's large corrections leave its
            # linearization); the attitude errors get their spreads, tied to nothing, the
            # heading that of an unknown one, and an IMU that does not turn cannot tell it
            # from the east gyro bias while it is still: the fine alignment leaves it alone.
            tilt = np.diag(P_psi)[:2].copy()
            P[PSI, :] = 0.0
            P[:, PSI] = 0.0
            P[0, 0], P[1, 1] = tilt
            P[2, 2] = HEADING_UNKNOWN_RAD ** 2
            if self._axes.shape[0] == 0:
                self._hold_heading_until_s = t_s + self.cfg.fine_align_s
        P[DV, :] = 0.0
        P[:, DV] = 0.0
        sv = max(self.cfg.zupt_sigma_mps, 1e-3)
        for i in range(3):  # the base's velocity: zero, within its sway
            P[3 + i, 3 + i] = sv ** 2 + res_v[i] ** 2
        self._zero_fixed()
        self.summary.aligned_C_nb = c_nb.copy()
        self.summary.aligned_P_psi = P[PSI, PSI].copy()

    def _propagate(self, st: NavStates, at: int, dt: float) -> None:
        if not self._buf:
            return
        c_ns = np.concatenate([b[0] for b in self._buf])
        w = np.concatenate([b[1] for b in self._buf])
        f = np.concatenate([b[2] for b in self._buf])
        self._buf = []
        lat, h = float(st.lat_rad[at]), float(st.h_m[at])
        g = float(earth.normal_gravity_mps2(lat, h))
        r_n, r_e = (float(x) for x in earth.radii(lat))
        _propagate_cov(np.ascontiguousarray(c_ns), np.ascontiguousarray(w),
                       np.ascontiguousarray(f), float(dt), lat, h,
                       np.ascontiguousarray(st.v_n[at]), self.cfg.omega_ie_rps, g, r_n, r_e,
                       self._q_diag, self.P)
        self._zero_fixed()

    def _zero_fixed(self) -> None:
        for i in self._fixed_idx:
            self.P[i, :] = 0.0
            self.P[:, i] = 0.0

    def _position_at(self, t_s: float) -> tuple[float, float, float]:
        """The solution's position at ``t_s`` [s], linear between the recent step ends."""
        tr = np.array(self._track)
        if tr.shape[0] == 0:
            raise ValueError("no solution recorded yet")
        return tuple(float(np.interp(t_s, tr[:, 0], tr[:, i])) for i in (1, 2, 3))

    def _update(self, nav: Navigator, st: NavStates, e: int, t_s: float) -> None:
        cfg = self.cfg
        s = self.summary
        s.epochs += 1
        rows: list[FloatArray] = []
        zs: list[FloatArray] = []
        rs: list[float] = []
        v = nav.v_n
        zupt = cfg.zupt == "always" or (
            cfg.zupt == "align" and t_s <= cfg.align_s + cfg.fine_align_s + 1e-9)
        if zupt:
            h = np.zeros((3, self.n))
            h[:, DV] = np.eye(3)
            rows.append(h)
            zs.append(v)
            rs += [cfg.zupt_sigma_mps ** 2] * 3
            s.zupt += 1
        o0, o1 = cfg.fix_outage_s
        if cfg.fix_every and e % cfg.fix_every == 0 and self.aiding.fix is not None:
            for fix in self.aiding.fix(e, t_s):
                t_fix = fix[3] if len(fix) > 3 else t_s
                if o0 < t_fix <= o1:
                    continue  # taken during the outage: not seen
                lat, lon, hh = nav.position
                if abs(t_s - t_fix) > 1e-6:
                    # a late fix: against the solution at its own stamp (the position error
                    # changes little over the delay); older than the remembered track: lost
                    if not self._track or t_fix < self._track[0][0] - 1e-9:
                        s.fix_dropped += 1
                        continue
                    lat, lon, hh = self._position_at(t_fix)
                dr = earth.ned_offset_m(fix[0], fix[1], fix[2], lat, lon, hh)
                h = np.zeros((3, self.n))
                h[:, DR] = np.eye(3)
                rows.append(h)
                zs.append(np.asarray(dr, dtype=float).reshape(3))
                rs += [cfg.fix_sigma_m ** 2] * 3
                s.fix += 1
        if cfg.velocity_every and e % cfg.velocity_every == 0 and \
                self.aiding.velocity is not None:
            v_b = self.aiding.velocity(e, t_s)
            if v_b is not None:
                c_bn = st.C_nb[-1].T
                h = np.zeros((3, self.n))
                h[:, PSI] = c_bn @ frames.skew(v)
                h[:, DV] = c_bn
                rows.append(h)
                zs.append(c_bn @ v - v_b)
                rs += [cfg.velocity_sigma_mps ** 2] * 3
                s.velocity += 1
        if not rows:
            return
        H = np.vstack(rows)
        z = np.concatenate(zs)
        R = np.diag(rs)
        P = self.P
        S = H @ P @ H.T + R
        K = np.linalg.solve(S, H @ P).T
        if t_s <= self._hold_heading_until_s + 1e-9:
            K[2, :] = 0.0  # an unobservable heading: not updated (Joseph form below)
        x = K @ z
        ikh = np.eye(self.n) - K @ H
        self.P = ikh @ P @ ikh.T + K @ R @ K.T
        self.P = 0.5 * (self.P + self.P.T)
        for i in self._fixed_idx:
            x[i] = 0.0
        self._zero_fixed()
        nav.correct(x[PSI], x[DV], x[DR])
        self.bias[: self.n - 9] += x[9:]
        _patch_last(st, nav)


def _patch_last(st: NavStates, nav: Navigator) -> None:
    """The last sample of a step shows the corrected state (a posteriori)."""
    st.C_ns[-1] = nav.C_ns
    st.C_nb[-1] = nav.C_nb
    st.v_n[-1] = nav.v_n
    st.lat_rad[-1], st.lon_rad[-1], st.h_m[-1] = nav.position


def chi2_band(dof: int) -> tuple[float, float]:
    """Two-sided 95 % quantiles of a chi-square distribution with ``dof`` degrees of freedom.

    The Wilson-Hilferty approximation (cube root of chi-square / dof nearly normal), within
    a fraction of a percent of the exact quantiles from a few tens of degrees of freedom: the
    band of the mean NEES of ``N`` runs of ``k`` states is ``chi2_band(N k) / N``.
    """
    z = 1.959963984540054
    a = 2.0 / (9.0 * dof)
    return (dof * (1.0 - a - z * math.sqrt(a)) ** 3, dof * (1.0 - a + z * math.sqrt(a)) ** 3)


def nees(err: ArrayLike, P: ArrayLike) -> FloatArray:
    """Normalized estimation error squared ``e^T P^-1 e`` of each row.

    Parameters
    ----------
    err : array_like, shape (m, k)
        True errors of the estimate.
    P : array_like, shape (m, k, k)
        The filter's covariance of them.

    Returns
    -------
    ndarray, shape (m,)
    """
    e = np.asarray(err, dtype=float)
    p = np.asarray(P, dtype=float)
    return np.einsum("mi,mi->m", e, np.linalg.solve(p, e[..., None])[..., 0])


# ---------------------------------------------------------------------------------------------
# covariance propagation (compiled)


@njit(cache=True)
def _matmul(a: FloatArray, b: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """``a @ b`` of square matrices, summed in index order (no BLAS in the kernels)."""
    n = a.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            s = 0.0
            for k in range(n):
                s += a[i, k] * b[k, j]
            out[i, j] = s
    return out


@njit(cache=True)
def _propagate_cov(c_ns: FloatArray, w_s: FloatArray, f_s: FloatArray, dt: float, lat: float,
                   h: float, v: FloatArray, om: float, g: float, r_n: float, r_e: float,
                   q: FloatArray, P: FloatArray) -> None:  # pragma: no cover - compiled
    """``P <- Phi P Phi^T + Q_d`` over one step (module docstring), in place.

    ``c_ns`` (m, 3, 3), ``w_s`` and ``f_s`` (m, 3): the navigator's sensor attitudes and the
    compensated samples of the step; ``q`` (n,): spectral densities per state.
    """
    n = P.shape[0]
    m = c_ns.shape[0]
    cm = np.zeros((3, 3))
    fn = np.zeros(3)
    kw = np.zeros((3, 3))
    kf = np.zeros((3, 3))
    for k in range(m):
        for i in range(3):
            for j in range(3):
                c = c_ns[k, i, j]
                cm[i, j] += c
                fn[i] += c * f_s[k, j]
                kw[i, j] += c * w_s[k, j]
                kf[i, j] += c * f_s[k, j]
    for i in range(3):
        fn[i] /= m
        for j in range(3):
            cm[i, j] /= m
            kw[i, j] /= m
            kf[i, j] /= m
    rm = r_n + h
    re = r_e + h
    sl = math.sin(lat)
    cl = math.cos(lat)
    tl = sl / cl
    vn, ve, vd = v[0], v[1], v[2]
    w_ie = np.array([om * cl, 0.0, -om * sl])
    w_en = np.array([ve / re, -vn / rm, -ve * tl / re])
    w_in = w_ie + w_en
    w_co = 2.0 * w_ie + w_en
    # derivatives of the rates with the velocity and position errors
    d_en_dv = np.zeros((3, 3))
    d_en_dv[0, 1] = 1.0 / re
    d_en_dv[1, 0] = -1.0 / rm
    d_en_dv[2, 1] = -tl / re
    d_r = np.zeros((3, 3))  # d(omega_ie + omega_en) / d(dr)
    d_r2 = np.zeros((3, 3))  # d(2 omega_ie + omega_en) / d(dr)
    d_ie_n = np.array([-om * sl / rm, 0.0, -om * cl / rm])
    d_en_n = np.array([0.0, 0.0, -ve / (cl * cl) / re / rm])
    d_en_d = np.array([ve / (re * re), -vn / (rm * rm), -ve * tl / (re * re)])
    for i in range(3):
        d_r[i, 0] = d_ie_n[i] + d_en_n[i]
        d_r2[i, 0] = 2.0 * d_ie_n[i] + d_en_n[i]
        d_r[i, 2] = d_en_d[i]
        d_r2[i, 2] = d_en_d[i]
    sv = np.zeros((3, 3))  # [v x]
    sv[0, 1] = -vd
    sv[0, 2] = ve
    sv[1, 0] = vd
    sv[1, 2] = -vn
    sv[2, 0] = -ve
    sv[2, 1] = vn
    F = np.zeros((n, n))
    for i in range(3):
        for j in range(3):
            F[i, 3 + j] = -d_en_dv[i, j]
            F[i, 6 + j] = -d_r[i, j]
            F[i, 9 + j] = cm[i, j]
            F[3 + i, 12 + j] = cm[i, j]
            a = 0.0
            b = 0.0
            for k in range(3):
                a += sv[i, k] * d_en_dv[k, j]
                b += sv[i, k] * d_r2[k, j]
            F[3 + i, 3 + j] = a
            F[3 + i, 6 + j] = b
            if n > 15:
                F[i, 15 + j] = kw[i, j]
                F[3 + i, 18 + j] = kf[i, j]
        F[6 + i, 3 + i] = 1.0
    # - [omega_in x] (psi), - [f_n x] (dv from psi), - [(2 omega_ie + omega_en) x] (dv)
    for vec, r0, c0 in ((w_in, 0, 0), (fn, 3, 0), (w_co, 3, 3)):
        x, y, z = vec[0], vec[1], vec[2]
        F[r0 + 0, c0 + 1] += z
        F[r0 + 0, c0 + 2] -= y
        F[r0 + 1, c0 + 0] -= z
        F[r0 + 1, c0 + 2] += x
        F[r0 + 2, c0 + 0] += y
        F[r0 + 2, c0 + 1] -= x
    F[5, 8] += 2.0 * g / math.sqrt(rm * re)
    # Phi = I + F dt + (F dt)^2 / 2
    phi = _matmul(F, F)
    for i in range(n):
        for j in range(n):
            phi[i, j] = F[i, j] * dt + 0.5 * phi[i, j] * dt * dt
        phi[i, i] += 1.0
    # P = Phi P Phi^T + (Phi Q Phi^T + Q) dt / 2
    tmp = _matmul(phi, P)
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            sq = 0.0
            for k in range(n):
                s += tmp[i, k] * phi[j, k]
                sq += phi[i, k] * q[k] * phi[j, k]
            if i == j:
                sq += q[i]
            val = s + 0.5 * sq * dt
            out[i, j] = val
            out[j, i] = val
    for i in range(n):
        for j in range(n):
            P[i, j] = out[i, j]


# ---------------------------------------------------------------------------------------------
# outputs (filter.csv, the summary)

_EST_UNITS = (("bg", "dph", 1.0 / DPH_TO_RPS), ("ba", "mps2", 1.0), ("kg", "ppm", 1e6),
              ("ka", "ppm", 1e6))
_NAV_UNITS = (("psi", "rad"), ("dv", "mps"), ("dr", "m"))


def _scales(n_states: int) -> FloatArray:
    """Factors from the SI error states to the display units of :func:`filter_columns`."""
    return np.concatenate([np.ones(9)] + [np.full(3, f) for _, _, f in _EST_UNITS])[:n_states]


def filter_columns(n_states: int) -> list[str]:
    """Header of ``filter.csv``: ``t_s``, the sensor-error estimates, every state's sigma."""
    axes = ("x", "y", "z")
    est = [f"{b}_{a}_{u}" for b, u, _ in _EST_UNITS for a in axes][: n_states - 9]
    ned = ("n", "e", "d")
    sig = [f"sigma_{b}_{a}_{u}" for b, u in _NAV_UNITS for a in ned]
    sig += [f"sigma_{c}" for c in est]
    return ["t_s", *est, *sig]


def filter_table(t_s: FloatArray, est: FloatArray, cov: FloatArray) -> FloatArray:
    """Rows of ``filter.csv`` (:func:`filter_columns`), shape (m, 1 + 2 n - 9)."""
    n = cov.shape[-1]
    k = _scales(n)
    sig = np.sqrt(np.maximum(np.diagonal(cov, axis1=-2, axis2=-1), 0.0)) * k
    return np.concatenate([np.asarray(t_s, dtype=float)[:, None], est * k[9:], sig], axis=1)


def filter_summary(est: FloatArray, cov: FloatArray, truth: dict[str, Any] | None,
                   counts: FilterSummary | None) -> dict[str, Any]:
    """The ``filter`` entry of ``summary.json`` at the last row.

    Parameters
    ----------
    est : ndarray, shape (n_states - 9,)
        Sensor-error estimates (SI).
    cov : ndarray, shape (n_states, n_states)
    truth : dict, optional
        The run's turn-on sensor errors in the scenario's units
        (:func:`rins_sim.world.imu_model.draw_unit`).
    counts : FilterSummary, optional
    """
    n = cov.shape[-1]
    cols = filter_columns(n)
    row = filter_table(np.zeros(1), np.asarray(est)[None], np.asarray(cov)[None])[0]
    names = cols[1: n - 8]
    out: dict[str, Any] = {
        "states": int(n),
        "estimate": {c: float(v) for c, v in zip(names, row[1: n - 8], strict=True)},
        "sigma": {c.removeprefix("sigma_"): float(v)
                  for c, v in zip(cols[n - 8:], row[n - 8:], strict=True)},
    }
    if truth is not None:
        true = np.concatenate([truth["gyro_bias_dph"], truth["accel_bias_mps2"],
                               truth["gyro_scale_factor_ppm"],
                               truth["accel_scale_factor_ppm"]])[: n - 9]
        out["true_turn_on"] = {c: float(v) for c, v in zip(names, true, strict=True)}
    if counts is not None:
        out["updates"] = {"epochs": counts.epochs, "zupt": counts.zupt, "fix": counts.fix,
                          "fix_dropped": counts.fix_dropped, "velocity": counts.velocity}
        out["aligned_at_s"] = counts.aligned_at_s
    return out
