"""Closed-form ensemble attitude error of a campaign cell, to set the ensemble against.

The gyro errors of a unit are linear in its parameters and noises (:mod:`rins_sim.world.
imu_model`): ``delta omega_s = d + (S + M) omega_is_s + w + b_gm + b_rrw`` with the turn-on
bias ``d``, scale factors ``S`` and misalignments ``M`` drawn per run (nominal plus
``*_sigma_*``), white noise ``w`` (ARW ``N``), a Gauss-Markov bias ``b_gm`` (sigma, tau,
stationary from the start) and a rate random walk ``b_rrw`` (``K``, from zero). Projected
into N with the true ``C_ns = C_nb C_bs`` of the cell's body and table and integrated, the
attitude error is open-loop

    psi(t) = -int_0^t C_ns(tau) delta omega_s(tau) dtau,

so its mean and covariance over the population follow exactly from a linear covariance
propagation of the state ``[psi, b_gm, b_rrw, p]`` (``p`` the 12 turn-on parameters):
``d psi = -C_ns (U(tau) p + b_gm + b_rrw) dtau - C_ns dW``, ``U = [I, diag(omega), the
misalignment regressors]``. The RMS of ``|psi|`` is ``sqrt(tr P_psi + |m_psi|^2)``. White
noise is rotation-invariant (``N^2 t`` per axis whatever the table does); the correlated
terms and the turn-on errors are modulated by the table, which is what a rotation scheme
does to them.

Valid while the open-loop view is (digest §5): a time short against the Schuler period
(84 min) and the Earth-rate coupling (``omega_ie t`` small; at 600 s the mechanization's
attitude differs from the open-loop integral by a few per cent for tilt), a stationary or
slowly moving body, no filter. Steps: ``dt`` at most 0.05 s and 1/40 of a table revolution.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rins_sim.world.imu_model import (
    DPH_TO_RPS,
    DPHPSH_TO_RPSPSS,
    DPSH_TO_RPSS,
    MISALIGNMENT_ORDER,
    PPM,
)
from rins_sim.world.scenario import Scenario

FloatArray = NDArray[np.float64]

MAX_STEPS = 400_000
"""Longest propagation (steps); a longer cell takes proportionally larger steps."""


def _regressor(omega_s: FloatArray) -> FloatArray:
    """``U`` of the 12 turn-on parameters (bias 3, scale factor 3, misalignment 6), (n, 3, 12)."""
    n = omega_s.shape[0]
    U = np.zeros((n, 3, 12))
    for i in range(3):
        U[:, i, i] = 1.0
        U[:, i, 3 + i] = omega_s[:, i]
    for j, (r, c) in enumerate(MISALIGNMENT_ORDER):
        U[:, r, 6 + j] = omega_s[:, c]
    return U


def attitude_rms_theory(scenario: Scenario, t_s: FloatArray) -> FloatArray:
    """RMS over the population of the open-loop ``|attitude error|`` [rad] at ``t_s``.

    Parameters
    ----------
    scenario : Scenario
        A campaign cell (its body, table and IMU sections).
    t_s : ndarray, shape (m,)
        Times since the start [s], ascending, within the run.

    Returns
    -------
    ndarray, shape (m,)
        ``sqrt(E |psi(t)|^2)`` [rad].
    """
    from rins_sim.world.simulate import World

    imu = scenario.imu
    t_s = np.asarray(t_s, dtype=float)
    t_end = float(t_s[-1]) if t_s.size else 0.0
    world = World.from_scenario(scenario)
    rate_max = float(np.max(np.abs(world.table.rates(np.linspace(0.0, max(t_end, 1e-9),
                                                                 2001))), initial=0.0))
    dt = 0.05 if rate_max == 0.0 else min(0.05, 2.0 * math.pi / rate_max / 40.0)
    n = max(1, min(MAX_STEPS, int(math.ceil(t_end / dt))))
    dt = t_end / n if t_end > 0.0 else 0.0
    tm = (np.arange(n) + 0.5) * dt  # midpoints of the steps
    tr = world.truth(tm)
    C_ns = tr.C_nb @ tr.C_bs
    A = C_ns @ _regressor(tr.omega_is_s)  # (n, 3, 12): d psi / d p per unit time

    p0 = np.concatenate([np.asarray(imu.gyro_bias_dph) * DPH_TO_RPS,
                         np.asarray(imu.gyro_scale_factor_ppm) * PPM,
                         np.asarray(imu.gyro_misalignment_ppm) * PPM])
    sp = np.concatenate([np.asarray(imu.gyro_bias_sigma_dph) * DPH_TO_RPS,
                         np.asarray(imu.gyro_scale_factor_sigma_ppm) * PPM,
                         np.asarray(imu.gyro_misalignment_sigma_ppm) * PPM])
    # turn-on parameters: psi = -G(t) p, G the running integral of A (exact, no loop)
    G = np.concatenate([np.zeros((1, 3, 12)), np.cumsum(A, axis=0) * dt])
    m_psi = G @ p0
    ms_turn_on = np.einsum("nij,j,nij->n", G, sp * sp, G) + np.einsum("ni,ni->n", m_psi, m_psi)

    N = imu.gyro_arw_dpsh * DPSH_TO_RPSS
    s_gm = imu.gyro_bias_instability_dph * DPH_TO_RPS
    tau = imu.gyro_bias_corr_time_s
    K = imu.gyro_rrw_dphpsh * DPHPSH_TO_RPSPSS
    t_grid = np.arange(n + 1) * dt
    ms_noise = 3.0 * N * N * t_grid
    if (s_gm > 0.0 and tau > 0.0) or K > 0.0:
        ms_noise = ms_noise + _correlated(C_ns, dt, s_gm if tau > 0.0 else 0.0, tau, K)
    ms = ms_turn_on + ms_noise
    return np.sqrt(np.interp(t_s, t_grid, ms))


def closed_form_curves(scenarios: Sequence[Scenario], t_s: FloatArray
                       ) -> list[FloatArray | None]:
    """:func:`attitude_rms_theory` of each cell without a filter (None for the others)."""
    return [attitude_rms_theory(sc, t_s) if sc.nav.filter == "none" else None
            for sc in scenarios]


def _ar1_sums(x: FloatArray, phi: float) -> FloatArray:
    """``y[0] = 0``, ``y[k+1] = phi y[k] + x[k]`` along axis 0, without a Python loop.

    In blocks short enough that ``phi**-L`` stays below ``e**40``: inside a block
    ``y[s+i] = phi**i (y[s] + sum_{j<i} phi**-(j+1) x[s+j])``, whose weighted terms are at
    most ``e**40`` and whose sum is scaled back at once (relative rounding of the terms).

    Parameters
    ----------
    x : ndarray, shape (n, ...)
    phi : float
        In ``[0, 1]``.

    Returns
    -------
    ndarray, shape (n + 1, ...)
    """
    n = x.shape[0]
    y = np.zeros((n + 1, *x.shape[1:]))
    if phi < 1e-150:  # a correlation time far below the step: phi y is below rounding
        y[1:] = x
        return y
    block = n if phi == 1.0 else max(1, int(40.0 / -math.log(phi)))
    for s in range(0, n, block):
        xb = x[s:s + block]
        i = np.arange(1, xb.shape[0] + 1, dtype=float)
        shape = (-1,) + (1,) * (x.ndim - 1)
        w_in = phi ** -i  # weights of x[s+j], j = i - 1
        w_out = phi ** i
        y[s + 1:s + 1 + xb.shape[0]] = w_out.reshape(shape) * (
            y[s] + np.cumsum(w_in.reshape(shape) * xb, axis=0))
    return y


def _correlated(C_ns: FloatArray, dt: float, s_gm: float, tau: float, K: float
                ) -> FloatArray:
    """``tr Cov psi`` from the Gauss-Markov and random-walk biases, modulated by ``C_ns``.

    Covariance of ``x = [psi, b_gm, b_rrw]`` (9) propagated exactly for the biases over each
    step (``phi = exp(-dt / tau)``) and with the step's mid-point ``C_k`` for ``psi``:
    ``psi' = psi - a C_k b_gm - dt C_k b_rrw + w_psi``, ``b_gm' = phi b_gm + w_b``,
    ``b_rrw' = b_rrw + w_r``. Its blocks have closed forms: ``Cov b_gm = s_gm^2 I`` (stationary),
    ``Cov b_rrw = K^2 dt k I``, the two uncorrelated; the cross-covariances are running sums
    of the ``C_k`` (an exponentially weighted one for ``b_gm``, :func:`_ar1_sums`), so the
    trace of ``Cov psi`` accumulates without a loop over the steps.

    Returns
    -------
    ndarray, shape (n + 1,)
        ``tr Cov psi`` [rad^2] at the step ends ``0, dt, ..., n dt``.
    """
    n = C_ns.shape[0]
    d_tr = np.zeros(n)  # increments of tr Cov psi over each step
    k = np.arange(n, dtype=float)
    if s_gm > 0.0:
        q = s_gm * s_gm
        phi = math.exp(-dt / tau)
        # integral of the Gauss-Markov bias over a step, in terms of its start value, and
        # the driving noise's share (exact first and second moments over one step)
        a = tau * (1.0 - phi)
        v_i = q * tau * tau * (2.0 * dt / tau - 3.0 + 4.0 * phi - phi * phi)  # its integral
        c_ib = q * tau * (1.0 - phi) ** 2  # integral with the new b
        # Cov(psi, b_gm)_k+1 = phi Cov(psi, b_gm)_k - (a phi q + c_ib) C_k
        P_pb = -(a * phi * q + c_ib) * _ar1_sums(C_ns, phi)[:-1]
        d_tr += -2.0 * a * np.einsum("kij,kij->k", P_pb, C_ns) + 3.0 * a * a * q + 3.0 * v_i
    if K > 0.0:
        kk = K * K
        # Cov(psi, b_rrw)_k+1 = Cov(psi, b_rrw)_k - K^2 dt^2 (k + 1/2) C_k
        w = -kk * dt * dt * (k + 0.5)
        P_pr = np.concatenate([np.zeros((1, 3, 3)),
                               np.cumsum(w[:, None, None] * C_ns, axis=0)[:-1]])
        d_tr += (-2.0 * dt * np.einsum("kij,kij->k", P_pr, C_ns) + 3.0 * kk * dt ** 3 * k
                 + kk * dt ** 3)
    return np.concatenate([[0.0], np.cumsum(d_tr)])
