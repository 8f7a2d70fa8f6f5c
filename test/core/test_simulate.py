"""simulate(): shapes, stamps, truth, encoder, and agreement with the streams."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from rins_sim.world import earth
from rins_sim.world.frames import rot_x
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import EncoderStream, ImuStream, World, simulate
from rins_sim.world.turntable import dcm_from_angles

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "config" / "paper"
D2R = np.pi / 180.0


def test_paper_case_shapes_stamps_and_truth():
    s = load_scenario(PAPER / "gyro_bias_rins.yaml", ["shared.duration_s=20.0",
                                                      "shared.epoch_s=1700000000.0"])
    r = simulate(s)
    n = 4000
    assert r.n == n and r.kind == "increment" and r.dt_s == 0.005
    np.testing.assert_array_equal(r.k, np.arange(1, n + 1))
    np.testing.assert_array_equal(r.t_s, 1.7e9 + np.arange(1, n + 1) * 0.005)
    for a in (r.omega_is_s, r.f_s, r.omega_true_s, r.f_true_s):
        assert a.shape == (n, 3)
    tr = r.truth
    assert tr.t_s.shape == (n + 1,) and tr.t_s[0] == 1.7e9
    assert tr.C_nb.shape == (n + 1, 3, 3) and tr.C_bs.shape == (n + 1, 3, 3)
    t_rel = np.arange(n + 1) * 0.005
    np.testing.assert_allclose(tr.C_bs, rot_x(36.0 * D2R * t_rel), atol=1e-13)
    np.testing.assert_array_equal(tr.C_nb, np.broadcast_to(np.eye(3), (n + 1, 3, 3)))
    np.testing.assert_array_equal(tr.v_n, 0.0)
    np.testing.assert_array_equal(tr.lat_rad, 35.7 * D2R)
    # Gyro bias only: measured - true = 30 deg/h on each axis, accelerometers perfect.
    np.testing.assert_allclose(r.omega_is_s - r.omega_true_s, 30.0 * D2R / 3600.0, rtol=1e-9)
    np.testing.assert_array_equal(r.f_s, r.f_true_s)
    # Earth rotation off: the gyros see the table rate only.
    np.testing.assert_allclose(r.omega_true_s, np.tile([36.0 * D2R, 0.0, 0.0], (n, 1)),
                               atol=1e-16)
    g = earth.normal_gravity_mps2(35.7 * D2R, 0.0)
    # The mean of a vector turning by Omega dt within the interval is shorter by sinc.
    half = 0.5 * 36.0 * D2R * 0.005
    np.testing.assert_allclose(np.linalg.norm(r.f_true_s, axis=1), g * np.sin(half) / half,
                               rtol=1e-14)


def test_encoder_outputs():
    s = load_scenario(PAPER / "accel_bias_rins.yaml", ["shared.duration_s=3.0",
                                                       "turntable.encoder_rate_hz=50.0"])
    r = simulate(s)
    e = r.encoder_imu
    assert e.t_s.shape == (601,) and e.angles_rad.shape == (601, 1)
    np.testing.assert_array_equal(e.t_s, r.truth.t_s)
    assert e.axes == ("x",)
    np.testing.assert_array_equal(e.axis_units, [[1.0, 0.0, 0.0]])
    np.testing.assert_allclose(dcm_from_angles(e.axes, e.angles_rad), r.truth.C_bs, atol=0)
    np.testing.assert_array_equal(e.angles_rad, r.truth.table_angles_rad)
    enc = r.encoder
    assert enc.t_s.shape == (151,)
    np.testing.assert_allclose(enc.t_s, np.arange(151) * 0.02, rtol=0, atol=1e-15)
    np.testing.assert_allclose(enc.rates_rps, 36.0 * D2R)
    # Quantized, delayed encoder.
    s2 = s.with_overrides(["turntable.encoder_resolution_deg=0.1",
                           "turntable.encoder_latency_s=0.01"])
    e2 = simulate(s2).encoder_imu
    assert e2.resolution_rad == pytest.approx(0.1 * D2R)
    true_delayed = 36.0 * D2R * (np.arange(601) * 0.005 - 0.01)
    assert np.all(np.abs(e2.angles_rad[:, 0] - true_delayed) <= 0.05 * D2R + 1e-12)


def test_streams_equal_simulate_bit_for_bit():
    s = load_scenario(REPO / "config" / "default.yaml", [
        "shared.duration_s=4.0", "shared.trajectory=straight_and_turn", "shared.straight_s=1.3",
        "turntable.scheme=indexing", "turntable.positions=8", "turntable.dwell_s=0.3",
        "turntable.rate_dps=300.0", "turntable.inner_axis=z"])
    r = simulate(s)
    imu = ImuStream(s)
    assert imu.remaining == r.n
    parts = [imu.next(m) for m in (1, 6, 50, 7)]
    parts.append(imu.next(imu.remaining))
    assert imu.remaining == 0
    for name in ("t_s", "omega_is_s", "f_s", "omega_true_s", "f_true_s"):
        np.testing.assert_array_equal(np.concatenate([getattr(p, name) for p in parts]),
                                      getattr(r, name))
    enc = EncoderStream(s)
    chunks = [enc.next(m) for m in (3, 1, enc.remaining - 4)]
    np.testing.assert_array_equal(np.concatenate([c.angles_rad for c in chunks]),
                                  r.encoder.angles_rad)
    np.testing.assert_array_equal(np.concatenate([c.t_s for c in chunks]), r.encoder.t_s)
    at_imu = EncoderStream(s, s.imu.rate_hz)
    np.testing.assert_array_equal(at_imu.next(r.n + 1).angles_rad, r.encoder_imu.angles_rad)
    assert r.encoder_imu.angles_rad.shape[1] == 2


def test_moving_truth_is_consistent_with_world():
    s = load_scenario(None, ["shared.duration_s=30.0", "shared.trajectory=straight_and_turn",
                             "shared.straight_s=10.0", "imu.rate_hz=100.0"])
    r = simulate(s)
    w = World.from_scenario(s)
    t = np.arange(r.n + 1) * r.dt_s
    st = w.body.state(t)
    np.testing.assert_array_equal(r.truth.lat_rad, st.lat_rad)
    np.testing.assert_array_equal(r.truth.C_nb, st.C_nb)
    moved = earth.ned_offset_m(st.lat_rad[0], st.lon_rad[0], st.h_m[0], st.lat_rad[-1],
                               st.lon_rad[-1], st.h_m[-1])
    assert np.linalg.norm(moved) > 200.0


def test_ideal_imu_has_no_error():
    s = load_scenario(None, ["shared.duration_s=2.0"])
    r = simulate(s)
    np.testing.assert_array_equal(r.omega_is_s, r.omega_true_s)
    np.testing.assert_array_equal(r.f_s, r.f_true_s)


def test_timing_one_hour_at_200_hz(capsys):
    """Print (not assert) the time to generate 720,000 samples of the default scenario."""
    s = load_scenario(REPO / "config" / "default.yaml", ["shared.duration_s=3600.0"])
    ImuStream(s).next(10)  # compile/cache the Gauss-Markov kernel
    t0 = time.perf_counter()
    x = ImuStream(s).next(720_000)
    t1 = time.perf_counter()
    r = simulate(s)
    t2 = time.perf_counter()
    assert x.omega_is_s.shape == (720_000, 3) and r.n == 720_000
    with capsys.disabled():
        print(f"\n[timing] 720000 IMU samples: {t1 - t0:.3f} s; full simulate(): {t2 - t1:.3f} s")


def test_offset_position_inverts_the_ned_offset():
    """A position moved by a NED offset (fixes, the filter's feedback) reads back as that
    offset: exactly to first order, so to micrometres for metre offsets."""
    rng = np.random.default_rng(5)
    lat = rng.uniform(-1.4, 1.4, 50)
    lon = rng.uniform(-3.0, 3.0, 50)
    h = rng.uniform(-100.0, 10000.0, 50)
    d = rng.normal(0.0, 10.0, (50, 3))
    moved = earth.offset_position(lat, lon, h, d)
    back = earth.ned_offset_m(lat, lon, h, *moved)
    assert np.max(np.abs(back - d)) < 1e-6
    one = earth.offset_position(float(lat[0]), float(lon[0]), float(h[0]), d[0])
    assert np.array_equal(np.array(one), np.array([m[0] for m in moved]))
