"""The marine trajectory: sea-state attitude and heave on a course, truth consistent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rins_nav.core.offline import run_offline
from rins_sim.world import earth
from rins_sim.world.body_motion import MarineBody, StraightAndTurn
from rins_sim.world.earth import EarthModel
from rins_sim.world.frames import skew
from rins_sim.world.imu_model import GL_NODES, SensorTruth
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import ImuStream, body_from_config

D2R = np.pi / 180.0
LAT, LON = 35.7 * D2R, 51.4 * D2R


def ship(**kw):
    p = dict(lat0_rad=LAT, lon0_rad=LON, h_m=0.0, heading0_rad=30.0 * D2R, speed_mps=8.0,
             straight_s=40.0, turn_rate_rps=1.0 * D2R, turn_rad=30.0 * D2R,
             earth_model=EarthModel(True), roll_amp_rad=5.0 * D2R, roll_period_s=10.0,
             pitch_amp_rad=2.0 * D2R, pitch_period_s=7.0, yaw_amp_rad=1.5 * D2R,
             yaw_period_s=12.0, heave_amp_m=1.0, heave_period_s=8.0)
    p.update(kw)
    return MarineBody(**p)


def test_marine_numerical_derivatives():
    b = ship()
    t = np.array([3.0, 17.3, 25.0, 39.1, 47.7, 66.6, 101.0, 123.4])
    h = 1e-3
    s0, sp, sm = b.state(t), b.state(t + h), b.state(t - h)
    rates = earth.position_rates(s0.lat_rad, s0.h_m, s0.v_n)
    # (differences of angles of 0.6 rad over 2 ms: rounding alone is a few 1e-8 relative)
    np.testing.assert_allclose((sp.lat_rad - sm.lat_rad) / (2 * h), rates[:, 0], rtol=3e-7)
    np.testing.assert_allclose((sp.lon_rad - sm.lon_rad) / (2 * h), rates[:, 1], rtol=3e-7)
    np.testing.assert_allclose((sp.h_m - sm.h_m) / (2 * h), rates[:, 2], atol=1e-8)
    w_ib, f_b = b.kinematics(t)
    w_ie = earth.omega_ie_n(s0.lat_rad)
    w_en = earth.omega_en_n(s0.lat_rad, s0.h_m, s0.v_n)
    f_n = np.einsum("nij,nj->ni", s0.C_nb, f_b)
    a_n = f_n - np.cross(2 * w_ie + w_en, s0.v_n) + earth.gravity_n(s0.lat_rad, s0.h_m)
    np.testing.assert_allclose((sp.v_n - sm.v_n) / (2 * h), a_n, atol=2e-7)
    w_nb = w_ib - np.einsum("nji,nj->ni", s0.C_nb, w_ie + w_en)
    dC = (sp.C_nb - sm.C_nb) / (2 * h)
    np.testing.assert_allclose(dC, s0.C_nb @ skew(w_nb), atol=1e-8)
    C = s0.C_nb
    np.testing.assert_allclose(C @ np.swapaxes(C, 1, 2), np.broadcast_to(np.eye(3), C.shape),
                               atol=1e-15)


def test_marine_angles_heave_and_track():
    b = ship(turn_rad=0.0)
    t = np.linspace(0.0, 120.0, 2401)
    st = b.state(t)
    C = st.C_nb
    roll = np.arctan2(C[:, 2, 1], C[:, 2, 2])
    pitch = -np.arcsin(C[:, 2, 0])
    yaw = np.arctan2(C[:, 1, 0], C[:, 0, 0])
    np.testing.assert_allclose(roll, 5.0 * D2R * np.sin(2 * np.pi * t / 10.0), atol=1e-14)
    np.testing.assert_allclose(pitch, 2.0 * D2R * np.sin(2 * np.pi * t / 7.0), atol=1e-14)
    np.testing.assert_allclose(yaw, 30.0 * D2R + 1.5 * D2R * np.sin(2 * np.pi * t / 12.0),
                               atol=1e-14)
    np.testing.assert_allclose(st.h_m, np.sin(2 * np.pi * t / 8.0), atol=1e-15)
    # the velocity stays along the course, at the speed
    np.testing.assert_allclose(np.hypot(st.v_n[:, 0], st.v_n[:, 1]), 8.0, rtol=1e-15)
    np.testing.assert_allclose(np.arctan2(st.v_n[:, 1], st.v_n[:, 0]), 30.0 * D2R, atol=1e-15)
    # calm sea: the marine body is the straight-and-turn track
    calm = ship(roll_amp_rad=0.0, pitch_amp_rad=0.0, yaw_amp_rad=0.0, heave_amp_m=0.0)
    ref = StraightAndTurn(LAT, LON, 0.0, 30.0 * D2R, 8.0, 40.0, 1.0 * D2R, 30.0 * D2R,
                          EarthModel(True))
    tt = np.array([5.0, 50.0, 500.0])
    np.testing.assert_allclose(calm.state(tt).lat_rad, ref.state(tt).lat_rad, atol=1e-15)
    np.testing.assert_allclose(calm.kinematics(tt)[1], ref.kinematics(tt)[1], atol=1e-12)


def test_marine_from_scenario_and_config_file():
    sc = load_scenario("config/marine.yaml")
    b = body_from_config(sc.world)
    assert isinstance(b, MarineBody)
    assert b.roll_amp_rad == pytest.approx(sc.world.roll_amplitude_deg * D2R)
    assert sc.nav.vertical_channel in ("fixed", "aided")


def test_error_free_ship_navigates_to_rounding_through_the_sea_state():
    # The truth is exact, so a perfect IMU on the ship (16-position table, trapezoidal moves)
    # navigates with errors at the level of the integration algorithms only: measured
    # 4.4e-8 rad, 1.6e-5 m/s, 0.6 mm (the table-aided step takes the body rate constant
    # over an interval while the table turns; a CINS on the same ship: 8e-12 rad).

    sc = load_scenario("config/marine.yaml", ["shared.duration_s=120.0",
                                              "nav.vertical_channel=free",
                                              "nav.output_rate_hz=1.0"])
    e = run_offline(sc, open_loop=False).errors
    assert np.max(np.abs(e.attitude_rad)) < 1e-7
    assert np.max(np.abs(e.velocity_mps)) < 5e-5
    assert np.max(np.abs(e.position_m)) < 2e-3


def test_ship_run_keeps_its_recorded_digits(monkeypatch):
    """The 16-position ship with the FOG preset: the digits recorded before the truth was compiled.

    The values were printed by the numpy-only generator and navigator (with ``repr``), with
    the 5-point rule of the sensor truth; the compiled sensor truth, the two threads and the
    navigator's reuse of ``C_bs`` must leave every bit. The 3-point rule the ship now takes
    (exact to rounding, ``test_imu_model.py``) moves them by rounding only.
    """
    cfg = Path(__file__).resolve().parents[2] / "config"
    sc = load_scenario([cfg / "marine.yaml", cfg / "presets" / "fog_navigation_grade.yaml"],
                       ["shared.duration_s=400.0"])
    att = [-5.461130770007946e-05, -1.2713808207763162e-06, -3.8497865771789134e-05]
    pos = [29.794226064797126, -9.7639157613488, 1.964386723728472e-15]
    few = run_offline(sc, open_loop=False)
    np.testing.assert_allclose(few.errors.attitude_rad[-1], att, rtol=1e-9)
    np.testing.assert_allclose(few.errors.position_m[-1][:2], pos[:2], rtol=1e-9)
    monkeypatch.setattr(SensorTruth, "nodes_for", lambda self, interval_s: GL_NODES)
    res = run_offline(sc, open_loop=False)
    assert res.errors.attitude_rad[-1].tolist() == att
    assert res.errors.position_m[-1].tolist() == pos
    stream = ImuStream(sc)
    last = stream.next(stream.n_total).omega_true_s[-1]
    assert last.tolist() == [0.05505934740646858, -0.01954706638376327, 0.006875181970240873]
