"""Campaign ensembles against closed forms (short stationary runs, Earth rotation off).

Each check pools ``n`` samples of a zero-mean normal error (N runs times the axes used) and
compares the ensemble standard deviation with the closed form. The relative sampling error
of a standard deviation from n normal samples is about 1 / sqrt(2 n); the tolerance is four
of those. With N = 500 runs that is 7.3 % over three axes and 8.9 % over two, so a sigma
wrong by 10 % fails (asserted below for each tolerance); the runs are seeded, so the test
is deterministic.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rins_nav.campaign.engine import run_errors
from rins_nav.campaign.plan import make_plan
from rins_sim.world.imu_model import DPH_TO_RPS, DPSH_TO_RPSS, MPSPH_TO_MPSSS
from rins_sim.world.scenario import load_scenario

N = 500
BASE = ["shared.duration_s=60.0", "shared.earth_rotation=false", "imu.rate_hz=50.0",
        "turntable.encoder_rate_hz=50.0", "nav.output_rate_hz=1.0", "imu.seed=11"]


def _tol(n_samples: int) -> float:
    tol = 4.0 / math.sqrt(2.0 * n_samples)
    assert tol < 0.1  # a sigma 10 % off fails
    return tol


def _ensemble(overrides: list[str], runs: int = N) -> tuple[np.ndarray, np.ndarray]:
    plan = make_plan(load_scenario(None, BASE + overrides), runs, cins_reference=False)
    cell = plan.cells[0]
    e = np.stack([run_errors(cell, i) for i in range(runs)])  # (N, T, 9)
    return plan.t_rel_s, e


def _pooled_std(x: np.ndarray) -> float:
    """Standard deviation of zero-mean samples (no mean removed), pooled over all axes."""
    return float(np.sqrt(np.mean(x * x)))


def test_cins_attitude_sigma_is_arw_sqrt_t():
    arw_dpsh = 1.0
    t, e = _ensemble(["turntable.scheme=none", f"imu.gyro_arw_dpsh={arw_dpsh}"])
    N_rpss = arw_dpsh * DPSH_TO_RPSS
    tol = _tol(3 * N)
    for j in (15, 30, 60):
        got = _pooled_std(e[:, j, 0:3])
        want = N_rpss * math.sqrt(t[j])
        assert abs(got / want - 1.0) < tol, (t[j], got, want)


def test_cins_attitude_sigma_is_sigma_b_t_for_a_turn_on_bias():
    s_dph = 50.0
    t, e = _ensemble(["turntable.scheme=none", f"imu.gyro_bias_sigma_dph=[{s_dph}, {s_dph}, "
                      f"{s_dph}]"])
    tol = _tol(3 * N)
    for j in (10, 30, 60):
        got = _pooled_std(e[:, j, 0:3])
        want = s_dph * DPH_TO_RPS * t[j]
        assert abs(got / want - 1.0) < tol, (t[j], got, want)
    # each run is a line through zero: the growth is t, not sqrt(t)
    ratio = _pooled_std(e[:, 60, 0:3]) / _pooled_std(e[:, 15, 0:3])
    assert ratio == pytest.approx(4.0, rel=0.01)


def test_cins_velocity_sigma_is_vrw_sqrt_t():
    vrw = 0.5
    t, e = _ensemble(["turntable.scheme=none", f"imu.accel_vrw_mpsph={vrw}"])
    tol = _tol(2 * N)
    for j in (15, 30, 60):
        got = _pooled_std(e[:, j, 3:5])  # north, east (the vertical channel diverges)
        want = vrw * MPSPH_TO_MPSSS * math.sqrt(t[j])
        assert abs(got / want - 1.0) < tol, (t[j], got, want)


def test_rins_bounds_a_modulated_random_bias():
    """Bias across the rotation axis x: std of E, D attitude = (2 sigma_b / Omega)|sin(Omega t/2)|.

    The bias vector (0, b_y, b_z) turns with the table in the E-D plane; its integral is a
    circle of radius |b|/Omega, so each component's ensemble sigma stays below
    2 sigma_b / Omega instead of growing as sigma_b t (CINS).
    """
    s_dph, rate_dps = 200.0, 18.0
    t, e = _ensemble(["turntable.scheme=continuous", f"turntable.rate_dps={rate_dps}",
                      f"imu.gyro_bias_sigma_dph=[0.0, {s_dph}, {s_dph}]"], runs=N)
    sb = s_dph * DPH_TO_RPS
    om = math.radians(rate_dps)
    bound = 2.0 * sb / om
    tol = _tol(2 * N)
    got = np.sqrt(np.mean(e[:, :, 1:3] ** 2, axis=(0, 2)))
    want = bound * np.abs(np.sin(0.5 * om * t))
    assert np.all(got <= bound * (1.0 + tol))
    assert np.max(np.abs(got - want)) < tol * bound
    assert got[-1] < 0.02 * sb * t[-1]  # CINS would be at sigma_b t


# -- the campaign page's closed form (rins_nav.campaign.theory) ----------------------------

def _magnitude_rms(e: np.ndarray) -> np.ndarray:
    """Ensemble RMS of |attitude error| at each stamp, from (runs, time, 9) errors."""
    return np.sqrt(np.mean(np.sum(e[:, :, 0:3] ** 2, axis=-1), axis=0))


@pytest.mark.parametrize("case, dof", [
    (["turntable.scheme=none", "imu.gyro_bias_sigma_dph=[40.0, 40.0, 40.0]",
      "imu.gyro_arw_dpsh=0.5", "imu.gyro_bias_instability_dph=30.0",
      "imu.gyro_bias_corr_time_s=20.0", "imu.gyro_rrw_dphpsh=200.0"], 3),
    (["turntable.scheme=continuous", "turntable.rate_dps=36.0",
      "imu.gyro_bias_sigma_dph=[40.0, 40.0, 40.0]",
      "imu.gyro_scale_factor_sigma_ppm=[300.0, 300.0, 300.0]",
      "imu.gyro_misalignment_sigma_ppm=[500.0, 500.0, 500.0, 500.0, 500.0, 500.0]",
      "imu.gyro_arw_dpsh=0.5", "imu.gyro_bias_instability_dph=30.0",
      "imu.gyro_bias_corr_time_s=20.0"], 1)], ids=["cins", "rins"])
def test_the_pages_closed_form_equals_the_ensemble(case, dof):
    """Every gyro error source of a population at once, fixed and turning at 36 deg/s: the
    ensemble RMS of |attitude error| equals :func:`attitude_rms_theory` within four
    sampling errors (``1 / sqrt(2 dof runs)``, dof the axes that carry the error), and the
    closed form with the table's modulation left out (the same IMU fixed) does not."""
    from rins_nav.campaign.theory import attitude_rms_theory

    runs = 300
    t, e = _ensemble(case, runs=runs)
    plan = make_plan(load_scenario(None, BASE + case), runs, cins_reference=False)
    got = _magnitude_rms(e)
    want = attitude_rms_theory(plan.cells[0].scenario, t)
    tol = 4.0 / math.sqrt(2.0 * dof * runs)
    for j in (10, 30, 60):
        assert abs(got[j] / want[j] - 1.0) < tol, (t[j], got[j], want[j], tol)
    if dof == 1:  # the modulation matters: the fixed IMU's form fails the same test
        fixed = load_scenario(None, BASE + [*case, "turntable.scheme=none"])
        assert abs(attitude_rms_theory(fixed, t)[60] / got[60] - 1.0) > tol


def _correlated_by_steps(C_ns, dt, s_gm, tau, K):
    """The 9-state covariance ``[psi, b_gm, b_rrw]`` propagated step by step, as a check."""
    n = C_ns.shape[0]
    phi = math.exp(-dt / tau) if s_gm > 0.0 else 0.0
    a = tau * (1.0 - phi) if s_gm > 0.0 else 0.0
    q = s_gm * s_gm
    P = np.zeros((9, 9))
    P[3:6, 3:6] = q * np.eye(3)
    out = [0.0]
    for k in range(n):
        C = C_ns[k]
        F = np.eye(9)
        F[0:3, 3:6], F[3:6, 3:6], F[0:3, 6:9] = -a * C, phi * np.eye(3), -dt * C
        Q = np.zeros((9, 9))
        if s_gm > 0.0:
            v_int = q * tau * tau * (2.0 * dt / tau - 3.0 + 4.0 * phi - phi * phi)
            Q[0:3, 0:3] = v_int * np.eye(3)
            Q[0:3, 3:6] = -q * tau * (1.0 - phi) ** 2 * C
            Q[3:6, 0:3] = Q[0:3, 3:6].T
            Q[3:6, 3:6] = q * (1.0 - phi * phi) * np.eye(3)
        Q[0:3, 0:3] += K * K * dt ** 3 / 3.0 * np.eye(3)
        Q[0:3, 6:9] = -K * K * dt * dt / 2.0 * C
        Q[6:9, 0:3] = Q[0:3, 6:9].T
        Q[6:9, 6:9] = K * K * dt * np.eye(3)
        P = F @ P @ F.T + Q
        out.append(np.trace(P[0:3, 0:3]))
    return np.array(out)


@pytest.mark.parametrize("s_gm, tau, K", [(2e-5, 1.0, 1e-7), (1e-5, 100.0, 0.0),
                                          (0.0, 0.0, 3e-7), (2e-5, 1e-6, 1e-7)])
def test_correlated_terms_equal_the_step_by_step_covariance(s_gm, tau, K):
    """The closed-form blocks of :func:`_correlated` (no loop over the steps) against the
    9-state covariance propagated one step at a time; ``tau = 1 s`` at ``dt = 0.05 s`` makes
    :func:`_ar1_sums` use several blocks, ``tau = 1 us`` a ``phi`` that underflows to 0."""
    from rins_nav.campaign.theory import _correlated
    from rins_sim.world.frames import rotvec_to_dcm

    rng = np.random.default_rng(3)
    C = rotvec_to_dcm(np.cumsum(rng.normal(0.0, 0.05, (3000, 3)), axis=0))
    want = _correlated_by_steps(C, 0.05, s_gm, tau, K)
    got = _correlated(C, 0.05, s_gm if tau > 0.0 else 0.0, tau, K)
    assert want[-1] > 0.0
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12 * want[-1])
