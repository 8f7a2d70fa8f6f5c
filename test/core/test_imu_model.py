"""IMU: sensor truth (digest 6.2), exact increments, error model (5)-(8), noise, chunking."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rins_sim.world import earth, imu_model
from rins_sim.world.body_motion import StationaryBody, StraightAndTurn
from rins_sim.world.earth import EarthModel
from rins_sim.world.imu_model import (
    DPH_TO_RPS,
    DPSH_TO_RPSS,
    MPSPH_TO_MPSSS,
    ImuErrorModel,
    ImuSimulator,
    NoiseModel,
    SensorTruth,
    misalignment_matrix,
    run_seed_sequences,
    scale_factor_matrix,
)
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import World
from rins_sim.world.turntable import make_turntable

REPO = Path(__file__).resolve().parents[2]
D2R = np.pi / 180.0
W = earth.WGS84_OMEGA_IE_RPS
LAT, LON = 35.7 * D2R, 51.4 * D2R
OMEGA = 36.0 * D2R


def _paper_truth(earth_rotation=True, **table):
    kw = dict(scheme="continuous", axis="x", rate_dps=36.0)
    kw.update(table)
    body = StationaryBody(LAT, LON, 0.0, 0.0, EarthModel(earth_rotation))
    return SensorTruth(body, make_turntable(**kw))


def test_paper_sensor_truth_closed_form():
    truth = _paper_truth()
    t = np.linspace(0.0, 50.0, 1001)
    w, f = truth.at(t)
    s, c = np.sin(OMEGA * t), np.cos(OMEGA * t)
    g = earth.normal_gravity_mps2(LAT, 0.0)
    expected_w = np.stack([np.full_like(t, OMEGA + W * np.cos(LAT)), -W * np.sin(LAT) * s,
                           -W * np.sin(LAT) * c], axis=1)
    np.testing.assert_allclose(w, expected_w, rtol=0, atol=1e-16)
    np.testing.assert_allclose(f, -g * np.stack([np.zeros_like(t), s, c], axis=1), atol=1e-14)


def test_increments_match_closed_form_integrals():
    truth = _paper_truth()
    dt = 0.005
    k = np.arange(1, 20001)
    a, b = (k - 1) * dt, k * dt
    wm, fm = truth.mean(a, b)
    # Means of sin/cos over [a, b] without cancellation.
    mid, hw = 0.5 * (a + b) * OMEGA, 0.5 * dt * OMEGA
    sinc = np.sin(hw) / hw
    mean_s, mean_c = np.sin(mid) * sinc, np.cos(mid) * sinc
    g = earth.normal_gravity_mps2(LAT, 0.0)
    np.testing.assert_allclose(wm[:, 0], OMEGA + W * np.cos(LAT), rtol=2e-16)
    # 1e-14 of the magnitudes: the phase Omega t itself carries ~1e-14 rad at t ~ 100 s.
    np.testing.assert_allclose(wm[:, 1], -W * np.sin(LAT) * mean_s, rtol=0, atol=5e-19)
    np.testing.assert_allclose(wm[:, 2], -W * np.sin(LAT) * mean_c, rtol=0, atol=5e-19)
    np.testing.assert_allclose(fm[:, 1], -g * mean_s, rtol=0, atol=1e-13)
    np.testing.assert_allclose(fm[:, 2], -g * mean_c, rtol=0, atol=1e-13)


def _ref_mean_x_table(table, a, b, w_b):
    """Brute force: closed form per constant-rate piece for a rotation about x."""
    out_w = []
    for ai, bi in zip(a, b, strict=True):
        edges = np.concatenate([[ai], table.breakpoints(ai, bi), [bi]])
        acc = np.zeros(3)
        for p, q in zip(edges[:-1], edges[1:], strict=True):
            th_p = table.angles([p])[0, 0]
            th_q = table.angles([q])[0, 0]
            r = table.rates([0.5 * (p + q)])[0, 0]
            L = q - p
            if r == 0.0:
                ms, mc = np.sin(th_p), np.cos(th_p)
            else:
                ms = (np.cos(th_p) - np.cos(th_q)) / (r * L)
                mc = (np.sin(th_q) - np.sin(th_p)) / (r * L)
            # C_sb w = R_x(th)^T w = [wx, c wy + s wz, -s wy + c wz]
            v = np.array([w_b[0], mc * w_b[1] + ms * w_b[2], -ms * w_b[1] + mc * w_b[2]])
            acc += L * (v + np.array([r, 0.0, 0.0]))
        out_w.append(acc / (bi - ai))
    return np.array(out_w)


@pytest.mark.parametrize(
    "table",
    [
        dict(scheme="reversing", rate_dps=90.0, reverse_every_revs=0.2013),
        dict(scheme="indexing", rate_dps=90.0, positions=4, dwell_s=0.0123),
    ],
)
def test_increments_exact_across_rate_steps(table):
    truth = _paper_truth(**table)
    dt = 0.005
    k = np.arange(1, 1601)
    a, b = (k - 1) * dt, k * dt
    wm, _ = truth.mean(a, b)
    # Several rate steps fall strictly inside intervals.
    bps = truth.table.breakpoints(0.0, b[-1])
    assert np.any(np.abs(bps / dt - np.round(bps / dt)) > 1e-3)
    w_b = earth.omega_ie_n(LAT)
    ref = _ref_mean_x_table(truth.table, a, b, w_b)
    np.testing.assert_allclose(wm, ref, rtol=0, atol=2e-15)
    # Without Earth rate the mean is exactly the angle change over dt.
    wm0, _ = _paper_truth(earth_rotation=False, **table).mean(a, b)
    dth = np.diff(truth.table.angles(np.concatenate([[0.0], b]))[:, 0])
    np.testing.assert_allclose(wm0[:, 0], dth / dt, rtol=0, atol=1e-12)


def _gl_reference(truth, a, b, nodes=12):
    """Means over ``[a, b]`` by a 12-point rule on ``truth.at`` (no breakpoint inside)."""
    x, wt = np.polynomial.legendre.leggauss(nodes)
    half, mid = 0.5 * (b - a), 0.5 * (a + b)
    acc_w, acc_f = 0.0, 0.0
    for xj, wj in zip(x, wt, strict=True):
        w, f = truth.at(mid + half * xj)
        acc_w, acc_f = acc_w + wj * w, acc_f + wj * f
    return 0.5 * acc_w, 0.5 * acc_f


def test_three_point_rule_bound_against_theory():
    """Beyond its limit the 3-point error follows ``c_3 (omega h)^6``, inside it vanishes."""
    from math import factorial

    c3 = factorial(3) ** 4 / (7 * factorial(6) ** 3)
    assert c3 * imu_model.GL3_MAX_PHASE ** 6 < 1e-16
    g = earth.normal_gravity_mps2(LAT, 0.0)
    for phase, fits in ((0.3, False), (0.02, True)):
        truth = _paper_truth(earth_rotation=False, rate_dps=np.rad2deg(phase / 0.005))
        assert (truth.nodes_for(0.005) == imu_model.GL_NODES_FEW) is fits
        truth.bandwidth_rps = 1e-9  # the 3-point rule whatever the motion
        k = np.arange(1, 2001)
        a, b = (k - 1) * 0.005, k * 0.005
        _, fm = truth.mean(a, b)
        mid, hw = 0.5 * (a + b) * phase / 0.005, 0.5 * phase
        exact_s = -g * np.sin(mid) * np.sin(hw) / hw  # f_y: -g sin(theta), its mean
        err = np.max(np.abs(fm[:, 1] - exact_s)) / g
        if fits:  # the rounding of the phase (up to 40 rad here) is 4e-15
            assert err < 1e-14
        else:
            assert 0.1 * c3 * phase**6 < err <= c3 * phase**6


@pytest.mark.parametrize("files", [["marine.yaml", "presets/fog_navigation_grade.yaml"],
                                   ["default.yaml"], ["paper/gyro_bias_rins.yaml"]])
def test_few_points_where_chosen_are_as_exact_as_five(files):
    """The ship, the default and a paper case choose 3 points at 200 Hz; against a 12-point
    reference they err no more than 5 points do (both at rounding)."""
    cfg = REPO / "config"
    sc = load_scenario([cfg / f for f in files])
    truth = World.from_scenario(sc).sensor
    h = 1.0 / sc.imu.rate_hz
    assert truth.nodes_for(h) == imu_model.GL_NODES_FEW
    k = np.concatenate([np.arange(1, 4001), np.arange(4_000_001, 4_004_001)])
    a, b = (k - 1) * h, k * h
    inside = np.ones(a.shape, dtype=bool)  # intervals with no breakpoint inside
    for bp in truth.table.breakpoints(0.0, b[-1] + h):
        inside &= ~((a < bp) & (bp < b))
    a, b = a[inside], b[inside]
    ref_w, ref_f = _gl_reference(truth, a, b)
    few_w, few_f = truth.mean(a, b)
    truth.bandwidth_rps = None  # the general rule
    five_w, five_f = truth.mean(a, b)
    for few, five, ref in ((few_w, five_w, ref_w), (few_f, five_f, ref_f)):
        scale = np.max(np.abs(ref))
        assert np.max(np.abs(few - ref)) <= 4.0 * np.max(np.abs(five - ref)) + 1e-15 * scale
        assert np.max(np.abs(few - ref)) < 1e-12 * scale


def test_unknown_or_fast_motion_keeps_five_points():
    cfg = REPO / "config"
    truth = World.from_scenario(load_scenario(cfg / "file_trajectory.yaml")).sensor
    assert truth.bandwidth_rps is None and truth.nodes_for(0.005) == imu_model.GL_NODES
    fast = _paper_truth(rate_dps=3600.0)
    assert fast.nodes_for(0.005) == imu_model.GL_NODES
    assert fast.nodes_for(0.0001) == imu_model.GL_NODES_FEW


def test_matrices_follow_eq7_eq8_index_convention():
    M = misalignment_matrix([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    expected = 1e-6 * np.array([[0.0, 1.0, 2.0], [3.0, 0.0, 4.0], [5.0, 6.0, 0.0]])
    np.testing.assert_allclose(M, expected, rtol=1e-15)
    np.testing.assert_allclose(scale_factor_matrix([7.0, 8.0, 9.0]),
                               1e-6 * np.diag([7.0, 8.0, 9.0]), rtol=1e-15)
    em = ImuErrorModel.from_params(gyro_bias_dph=[30.0, 0.0, -30.0],
                                   gyro_misalignment_ppm=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                                   accel_scale_factor_ppm=[0.0, 0.0, 30.0],
                                   accel_misalignment_ppm=[0.0, 0.0, 0.0, 50.0, 0.0, 0.0])
    # k_gxy couples the true y rate into the x gyro output.
    err = em.gyro_error(np.array([0.0, 2.0, 0.0]))
    np.testing.assert_allclose(err, [30.0 * DPH_TO_RPS + 2e-6, 0.0, -30.0 * DPH_TO_RPS])
    # CINS accel: f = [0, 0, -g]: delta f = [0, -k_ayz g, -k_az g] (eqs. 38 and 47).
    g = 9.8
    np.testing.assert_allclose(em.accel_error(np.array([[0.0, 0.0, -g]])),
                               [[0.0, -50e-6 * g, -30e-6 * g]], rtol=1e-14)


def test_error_model_is_the_linear_map_on_random_inputs():
    rng = np.random.default_rng(7)
    p = dict(gyro_bias_dph=rng.normal(size=3), accel_bias_mps2=rng.normal(size=3),
             gyro_scale_factor_ppm=rng.normal(size=3) * 100, accel_scale_factor_ppm=rng.normal(
                 size=3) * 100, gyro_misalignment_ppm=rng.normal(size=6) * 100,
             accel_misalignment_ppm=rng.normal(size=6) * 100)
    em = ImuErrorModel.from_params(**p)
    x = rng.normal(size=(20, 3))
    Kg = np.diag(p["gyro_scale_factor_ppm"] * 1e-6) + misalignment_matrix(
        p["gyro_misalignment_ppm"])
    np.testing.assert_allclose(em.gyro_error(x), p["gyro_bias_dph"] * DPH_TO_RPS + x @ Kg.T,
                               rtol=1e-13, atol=1e-20)
    Ka = np.diag(p["accel_scale_factor_ppm"] * 1e-6) + misalignment_matrix(
        p["accel_misalignment_ppm"])
    np.testing.assert_allclose(em.accel_error(x), p["accel_bias_mps2"] + x @ Ka.T, rtol=1e-13)
    assert em.gyro_error(x[0]).shape == (3,)


def _busy_simulator(seed=5, output="increment"):
    body = StraightAndTurn(LAT, LON, 100.0, 0.3, 12.0, 1.3, 20.0 * D2R, 45.0 * D2R,
                           EarthModel(True))
    table = make_turntable("reversing", "y", rate_dps=100.0, reverse_every_revs=0.1)
    errors = ImuErrorModel.from_params([10.0, -5.0, 3.0], [0.01, 0.02, -0.03],
                                       [100.0, 200.0, 300.0], [50.0, -60.0, 70.0],
                                       [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
                                       [6.0, 5.0, 4.0, 3.0, 2.0, 1.0])
    noise = NoiseModel(0.1 * DPSH_TO_RPSS, 0.02 * MPSPH_TO_MPSSS, 2.0 * DPH_TO_RPS, 50.0,
                       3e-4, 80.0)
    return ImuSimulator(SensorTruth(body, table), errors, noise, 200.0, output, seed, 1.7e9)


@pytest.mark.parametrize("output", ["increment", "rate"])
def test_chunk_invariance_bit_for_bit(output):
    n = 700
    full = _busy_simulator(output=output).next(n)
    for chunk in (1, 7, 64):
        sim = _busy_simulator(output=output)
        parts = []
        left = n
        while left:
            m = min(chunk, left)
            parts.append(sim.next(m))
            left -= m
        for name in ("k", "t_s", "omega_is_s", "f_s", "omega_true_s", "f_true_s"):
            got = np.concatenate([getattr(p, name) for p in parts])
            np.testing.assert_array_equal(got, getattr(full, name), err_msg=f"{name} {chunk}")


def test_samples_until_and_stamps():
    sim = _busy_simulator()
    a = sim.samples_until(1.7e9 + 0.0125)
    np.testing.assert_array_equal(a.k, [1, 2])
    b = sim.samples_until(1.7e9 + 0.02)
    np.testing.assert_array_equal(b.k, [3, 4])
    np.testing.assert_array_equal(b.t_s, 1.7e9 + np.array([3, 4]) * 0.005)
    assert sim.samples_until(1.7e9).k.size == 0


def test_seeded_repeatability():
    a = _busy_simulator(seed=11).next(300)
    b = _busy_simulator(seed=11).next(300)
    c = _busy_simulator(seed=12).next(300)
    np.testing.assert_array_equal(a.omega_is_s, b.omega_is_s)
    np.testing.assert_array_equal(a.f_s, b.f_s)
    assert not np.array_equal(a.omega_is_s, c.omega_is_s)
    np.testing.assert_array_equal(a.omega_true_s, c.omega_true_s)


def _static_sim(noise, seed=3, rate_hz=200.0):
    truth = _paper_truth(scheme="none")
    return ImuSimulator(truth, ImuErrorModel.from_params(), noise, rate_hz, "increment", seed)


def test_white_noise_statistics():
    arw, vrw = 0.3, 0.05
    sim = _static_sim(NoiseModel(gyro_arw_rpss=arw * DPSH_TO_RPSS,
                                 accel_vrw_mpsss=vrw * MPSPH_TO_MPSSS))
    s = sim.next(200_000)
    dw = s.omega_is_s - s.omega_true_s
    df = s.f_s - s.f_true_s
    sig_w = arw * DPSH_TO_RPSS / np.sqrt(0.005)
    sig_f = vrw * MPSPH_TO_MPSSS / np.sqrt(0.005)
    np.testing.assert_allclose(dw.std(axis=0), sig_w, rtol=0.01)
    np.testing.assert_allclose(df.std(axis=0), sig_f, rtol=0.01)
    assert np.all(np.abs(dw.mean(axis=0)) < 4 * sig_w / np.sqrt(200_000))
    # Independent between axes and samples.
    assert abs(np.corrcoef(dw[:, 0], dw[:, 1])[0, 1]) < 0.01
    assert abs(np.corrcoef(dw[1:, 0], dw[:-1, 0])[0, 1]) < 0.01


def test_noise_is_numpys_stream_of_the_seeds():
    """The normals drawn inside the measurement kernel are NumPy's: the Gauss-Markov start
    (6), then 12 a sample from ``default_rng(seed)`` and 6 a sample from the rate-random-walk
    stream, in any chunking."""
    arw, rrw = 0.3 * DPSH_TO_RPSS, 2.0 * DPH_TO_RPS / 60.0
    sim = _static_sim(NoiseModel(gyro_arw_rpss=arw, gyro_rrw_rpsps=rrw), seed=7)
    s = [sim.next(n) for n in (1, 499, 1000)]
    dw = np.concatenate([x.omega_is_s - x.omega_true_s for x in s])
    z = np.random.default_rng(7)
    z.standard_normal(6)
    white = z.standard_normal((1500, 12))[:, :3] * arw / np.sqrt(0.005)
    zr = np.random.default_rng(run_seed_sequences(7)["rrw"]).standard_normal((1500, 6))
    walk = np.cumsum(zr[:, :3] * rrw * np.sqrt(0.005), axis=0)
    np.testing.assert_allclose(dw, white + walk, rtol=1e-9, atol=1e-15)


def test_gauss_markov_variance_and_correlation():
    sigma, tau = 5.0 * DPH_TO_RPS, 0.1
    sim = _static_sim(NoiseModel(gyro_gm_sigma_rps=sigma, gyro_gm_tau_s=tau,
                                 accel_gm_sigma_mps2=1e-3, accel_gm_tau_s=tau))
    s = sim.next(400_000)  # 2000 s = 20000 correlation times
    b = s.omega_is_s - s.omega_true_s
    np.testing.assert_allclose(b.std(axis=0), sigma, rtol=0.05)
    np.testing.assert_allclose((s.f_s - s.f_true_s).std(axis=0), 1e-3, rtol=0.05)
    lag = int(round(tau / 0.005))
    rho = np.mean([np.corrcoef(b[lag:, i], b[:-lag, i])[0, 1] for i in range(3)])
    assert rho == pytest.approx(np.exp(-1.0), abs=0.03)
    # Started from the stationary distribution: the first samples already have std sigma.
    firsts = np.array([_static_sim(sim.noise, seed=i).next(1).omega_is_s[0] for i in range(400)])
    firsts -= s.omega_true_s[0]
    np.testing.assert_allclose(firsts.std(), sigma, rtol=0.1)


def test_rate_output_samples_instantaneous_truth():
    sim = ImuSimulator(_paper_truth(), ImuErrorModel.from_params(), NoiseModel(), 100.0, "rate")
    s = sim.next(50)
    w, f = sim.truth.at(np.arange(1, 51) * 0.01)
    np.testing.assert_array_equal(s.omega_is_s, w)
    np.testing.assert_array_equal(s.f_s, f)


def test_simulator_refusals():
    truth = _paper_truth()
    with pytest.raises(ValueError, match="unknown IMU output"):
        ImuSimulator(truth, ImuErrorModel.from_params(), NoiseModel(), 100.0, "delta")
    with pytest.raises(ValueError, match="rate_hz"):
        ImuSimulator(truth, ImuErrorModel.from_params(), NoiseModel(), 0.0)


@pytest.mark.parametrize("overrides", [
    ["shared.trajectory=marine", "turntable.scheme=indexing", "turntable.positions=16",
     "turntable.axis=z", "turntable.inner_axis=y", "turntable.rate_dps=90.0",
     "turntable.dwell_s=0.5", "turntable.max_accel_dps2=400.0", "shared.straight_s=3.0",
     "shared.turn_rate_dps=30.0"],
    ["shared.trajectory=marine", "turntable.scheme=two_axis", "turntable.inner_rate_dps=7.0",
     "turntable.start_angle_deg=-0.0"],
    ["turntable.scheme=reversing", "turntable.rate_dps=200.0"],
    ["turntable.scheme=none", "nav.mode=cins"],
    ["turntable.scheme=indexing", "turntable.positions=8", "turntable.index_axes=1",
     "turntable.dwell_s=0.3", "turntable.rate_dps=360.0"],
])
def test_compiled_sensor_truth_is_the_numpy_reference_bit_for_bit(overrides):
    """The compiled kinematics (stationary, ship) and table give the numpy code's bits."""
    from rins_sim.world.simulate import World

    sc = load_scenario(None, ["shared.duration_s=20.0", *overrides])
    sensor = World.from_scenario(sc).sensor
    t = np.concatenate([np.linspace(0.0, 20.0, 40001), [0.5, 3.0, 3.5]])
    fast = sensor._compiled(t)
    assert fast is not None
    ref = sensor._components(t)
    for got, comps in zip(fast, ref, strict=True):
        want = np.stack([np.broadcast_to(c, t.shape) for c in comps], axis=1)
        assert np.array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))
