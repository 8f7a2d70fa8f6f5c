"""Body truth: stationary closed forms and straight-and-turn consistency."""

from __future__ import annotations

import numpy as np
import pytest

from rins_sim.world import earth
from rins_sim.world.body_motion import StationaryBody, StraightAndTurn
from rins_sim.world.earth import EarthModel
from rins_sim.world.frames import rot_z, skew
from rins_sim.world.scenario import default_scenario
from rins_sim.world.simulate import body_from_config

D2R = np.pi / 180.0
W = earth.WGS84_OMEGA_IE_RPS
LAT, LON, H = 35.7 * D2R, 51.4 * D2R, 1200.0


def test_stationary_paper_case():
    b = StationaryBody(LAT, LON, H, 0.0, EarthModel(True))
    t = np.linspace(0.0, 100.0, 11)
    w, f = b.kinematics(t)
    g = earth.normal_gravity_mps2(LAT, H)
    np.testing.assert_allclose(f, np.tile([0.0, 0.0, -g], (11, 1)), atol=1e-15)
    np.testing.assert_allclose(w, np.tile([W * np.cos(LAT), 0.0, -W * np.sin(LAT)], (11, 1)),
                               atol=1e-20)
    st = b.state(t)
    np.testing.assert_array_equal(st.C_nb, np.broadcast_to(np.eye(3), (11, 3, 3)))
    np.testing.assert_array_equal(st.v_n, 0.0)
    np.testing.assert_array_equal(st.lat_rad, LAT)
    np.testing.assert_array_equal(st.lon_rad, LON)
    np.testing.assert_array_equal(st.h_m, H)
    assert b.breakpoints(0.0, 100.0).size == 0


def test_stationary_heading_and_no_earth_rotation():
    b = StationaryBody(LAT, LON, H, 90.0 * D2R, EarthModel(True))
    w, f = b.kinematics(np.zeros(1))
    # Body x points east: Earth rate north component appears on -y.
    np.testing.assert_allclose(w[0], [0.0, -W * np.cos(LAT), -W * np.sin(LAT)], atol=1e-20)
    np.testing.assert_allclose(f[0, 2], -earth.normal_gravity_mps2(LAT, H))
    np.testing.assert_allclose(b.state([0.0]).C_nb[0], rot_z(90.0 * D2R))
    w0, _ = StationaryBody(LAT, LON, H, 0.3, EarthModel(False)).kinematics(np.zeros(2))
    np.testing.assert_array_equal(w0, 0.0)


def _traj(earth_rotation=True, **kw):
    p = dict(lat0_rad=LAT, lon0_rad=LON, h_m=H, heading0_rad=20.0 * D2R, speed_mps=15.0,
             straight_s=20.0, turn_rate_rps=4.5 * D2R, turn_rad=90.0 * D2R)
    p.update(kw)
    return StraightAndTurn(**p, earth_model=EarthModel(earth_rotation))


def test_straight_and_turn_heading_profile():
    b = _traj()
    # Cycle: 20 s straight, 20 s turn (90 deg at 4.5 deg/s).
    t = np.array([10.0, 30.0, 50.0, 70.0, 90.0])
    st = b.state(t)
    psi = np.arctan2(st.C_nb[:, 1, 0], st.C_nb[:, 0, 0]) / D2R
    np.testing.assert_allclose(psi, [20.0, 65.0, 110.0, 155.0, 200.0 - 360.0], atol=1e-10)
    speed = np.linalg.norm(st.v_n, axis=1)
    np.testing.assert_allclose(speed, 15.0, rtol=1e-15)
    np.testing.assert_allclose(b.breakpoints(5.0, 85.0), [20.0, 40.0, 60.0, 80.0])
    np.testing.assert_allclose(st.C_nb[:, 2], np.tile([0.0, 0.0, 1.0], (5, 1)))  # level


def test_straight_and_turn_numerical_derivatives():
    b = _traj()
    t = np.array([3.0, 17.3, 25.0, 39.1, 47.7, 66.6, 101.0, 123.4])
    h = 1e-3
    s0, sp, sm = b.state(t), b.state(t + h), b.state(t - h)
    # Position rates.
    rates = earth.position_rates(s0.lat_rad, s0.h_m, s0.v_n)
    np.testing.assert_allclose((sp.lat_rad - sm.lat_rad) / (2 * h), rates[:, 0], rtol=1e-7)
    np.testing.assert_allclose((sp.lon_rad - sm.lon_rad) / (2 * h), rates[:, 1], rtol=1e-7)
    # Velocity derivative recovered from the specific force.
    w_ib, f_b = b.kinematics(t)
    w_ie = earth.omega_ie_n(s0.lat_rad)
    w_en = earth.omega_en_n(s0.lat_rad, s0.h_m, s0.v_n)
    f_n = np.einsum("nij,nj->ni", s0.C_nb, f_b)
    a_n = f_n - np.cross(2 * w_ie + w_en, s0.v_n) + earth.gravity_n(s0.lat_rad, s0.h_m)
    np.testing.assert_allclose((sp.v_n - sm.v_n) / (2 * h), a_n, atol=2e-7)
    # Attitude: dC_nb/dt = C_nb [omega_nb_b x], omega_nb_b = omega_ib_b - C_bn omega_in_n.
    w_nb = w_ib - np.einsum("nji,nj->ni", s0.C_nb, w_ie + w_en)
    dC = (sp.C_nb - sm.C_nb) / (2 * h)
    np.testing.assert_allclose(dC, s0.C_nb @ skew(w_nb), atol=1e-8)


def test_straight_and_turn_position_against_independent_rk4():
    b = _traj()
    T = 160.0  # four cycles; RK4 steps land on every segment boundary
    dt = 0.01
    n = int(round(T / dt))
    t0 = np.arange(n) * dt
    eps = 1e-12  # evaluate each segment's velocity strictly inside the step
    v_a = b.state(t0 + eps).v_n
    v_m = b.state(t0 + dt / 2).v_n
    v_b = b.state(t0 + dt - eps).v_n

    def f(v, la):
        R_n, R_e = earth.radii(la)
        return v[0] / (R_n + H), v[1] / ((R_e + H) * np.cos(la))

    lat, lon = LAT, LON
    lats, lons = [lat], [lon]
    for k in range(n):
        k1 = f(v_a[k], lat)
        k2 = f(v_m[k], lat + dt / 2 * k1[0])
        k3 = f(v_m[k], lat + dt / 2 * k2[0])
        k4 = f(v_b[k], lat + dt * k3[0])
        lat, lon = (lat + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                    lon + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))
        lats.append(lat)
        lons.append(lon)
    idx = np.arange(0, n + 1, 1000)
    st = b.state(idx * dt)
    np.testing.assert_allclose(st.lat_rad, np.array(lats)[idx], rtol=0, atol=2e-14)
    np.testing.assert_allclose(st.lon_rad, np.array(lons)[idx], rtol=0, atol=2e-14)
    # Something actually moved (a square of 600 m legs, back near the start at T).
    assert np.max(np.abs(st.lat_rad - LAT)) * 6.37e6 > 300.0


def test_state_is_order_independent_and_extends_on_demand():
    b1, b2 = _traj(), _traj()
    t = np.random.default_rng(1).uniform(0.0, 2000.0, 500)
    s1 = b1.state(t)
    order = np.argsort(t)
    s2 = b2.state(t[order][:250])
    s3 = b2.state(t[order][250:])
    np.testing.assert_array_equal(np.concatenate([s2.lat_rad, s3.lat_rad]), s1.lat_rad[order])
    np.testing.assert_array_equal(np.concatenate([s2.lon_rad, s3.lon_rad]), s1.lon_rad[order])


def test_straight_only_and_circle():
    b = _traj(turn_rad=0.0)
    assert b.breakpoints(0.0, 1e3).size == 0
    st = b.state(np.array([0.0, 500.0]))
    np.testing.assert_allclose(st.v_n, np.tile(15.0 * np.array([np.cos(0.349066), np.sin(
        0.349066), 0.0]), (2, 1)), atol=1e-5)
    c = _traj(straight_s=0.0, turn_rad=360.0 * D2R, turn_rate_rps=6.0 * D2R)
    w, _ = c.kinematics(np.array([1.0, 59.0]))
    assert np.all(np.abs(w[:, 2] - 6.0 * D2R) < 1e-4)


def test_no_earth_rotation_removes_earth_rate_only():
    b_on, b_off = _traj(True), _traj(False)
    t = np.array([5.0, 30.0])
    w_on, f_on = b_on.kinematics(t)
    w_off, f_off = b_off.kinematics(t)
    st = b_on.state(t)
    d = np.einsum("nji,nj->ni", st.C_nb, earth.omega_ie_n(st.lat_rad))
    np.testing.assert_allclose(w_on - w_off, d, atol=1e-18)
    assert not np.allclose(f_on, f_off, rtol=0, atol=1e-6)  # Coriolis differs


def test_body_from_config():
    s = default_scenario()
    assert isinstance(body_from_config(s.world), StationaryBody)
    s2 = s.with_overrides(["shared.trajectory=straight_and_turn"])
    b = body_from_config(s2.world)
    assert isinstance(b, StraightAndTurn)
    assert b.speed_mps == 10.0


def test_negative_time_refused():
    with pytest.raises(ValueError, match="t >= 0"):
        _traj().state(np.array([-1.0]))
