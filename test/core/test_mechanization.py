"""Strapdown mechanization: ideal-sensor accuracy, chunk invariance, encoder handling, API."""

from __future__ import annotations

import numpy as np
import pytest

from rins_nav.core.mechanization import (
    Navigator,
    NavStates,
    TableMemo,
    c_bs_from_encoder,
    interpolate_encoder,
    unwrap_encoder,
)
from rins_nav.core.nav_errors import nav_errors
from rins_sim.world import frames
from rins_sim.world.earth import WGS84_OMEGA_IE_RPS, EarthModel
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import SimulationResult, simulate
from rins_sim.world.turntable import dcm_from_angles

HOUR = 3600.0


def scenario(duration_s: float, *overrides: str):
    return load_scenario(None, [f"shared.duration_s={duration_s!r}", *overrides])


def make_navigator(sim: SimulationResult, *, rins: bool, earth_model: EarthModel | None = None,
                   **kw) -> Navigator:
    tr = sim.truth
    enc = sim.encoder_imu
    if earth_model is None:
        earth_model = EarthModel(sim.scenario.world.earth_rotation)
    if rins:
        return Navigator(0.0, tr.C_nb[0], tr.v_n[0], tr.lat_rad[0], tr.lon_rad[0], tr.h_m[0],
                         axes=enc.axes, angles0_rad=enc.angles_rad[0],
                         rates0_rps=enc.rates_rps[0], earth_model=earth_model, **kw)
    return Navigator(0.0, tr.C_nb[0], tr.v_n[0], tr.lat_rad[0], tr.lon_rad[0], tr.h_m[0],
                     earth_model=earth_model, **kw)


def navigate(sim: SimulationResult, *, rins: bool, chunks=None, angles=None,
             **kw) -> NavStates:
    """Navigate a simulation from its IMU samples and the encoder at the IMU stamps
    (``angles``: other encoder angles at the IMU stamps, the first row at the start)."""
    nav = make_navigator(sim, rins=rins, **kw)
    t = sim.k * sim.dt_s
    enc = sim.encoder_imu
    ang = enc.angles_rad if angles is None else angles
    n = sim.n
    edges = [0, n] if chunks is None else chunks
    parts = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if rins:
            parts.append(nav.update_rates(t[a:b], sim.omega_is_s[a:b], sim.f_s[a:b],
                                          ang[1 + a:1 + b], enc.rates_rps[1 + a:1 + b]))
        else:
            parts.append(nav.update_rates(t[a:b], sim.omega_is_s[a:b], sim.f_s[a:b]))
    return NavStates.concatenate(parts)


def errors(sim: SimulationResult, out: NavStates, every: int = 1):
    tr = sim.truth
    i = np.arange(every - 1, sim.n, every)
    C_true = tr.C_nb[1:][i]
    return nav_errors(out.t_s[i], C_true, tr.v_n[1:][i], tr.lat_rad[1:][i],
                      tr.lon_rad[1:][i], tr.h_m[1:][i], out.C_nb[i], out.v_n[i],
                      out.lat_rad[i], out.lon_rad[i], out.h_m[i])


def max_errors(e):
    return (float(np.abs(e.attitude_rad).max()), float(np.abs(e.position_m).max()),
            float(np.abs(e.velocity_mps).max()))


# ---------------------------------------------------------------------------------------------
# ideal sensors


@pytest.mark.parametrize("case", ["cins", "rins_x_360"])
def test_ideal_stationary_one_hour(case):
    over = (["turntable.scheme=none", "nav.mode=cins"] if case == "cins"
            else ["turntable.scheme=continuous", "turntable.axis=x", "turntable.rate_dps=360.0"])
    sim = simulate(scenario(HOUR, "shared.earth_rotation=true", *over))
    out = navigate(sim, rins=case != "cins")
    att, pos, _ = max_errors(errors(sim, out, every=20))
    assert att < 1e-9
    assert pos < 1e-3


def test_ideal_two_axis_coning_one_hour():
    sim = simulate(scenario(HOUR, "shared.earth_rotation=true", "turntable.scheme=two_axis",
                            "turntable.axis=z", "turntable.rate_dps=360.0",
                            "turntable.inner_axis=x", "turntable.inner_rate_dps=270.0"))
    out = navigate(sim, rins=True)
    att, pos, _ = max_errors(errors(sim, out, every=20))
    assert att < 1e-7
    assert pos < 1e-2


@pytest.mark.parametrize("over", [
    ("turntable.scheme=none", "nav.mode=cins"),
    ("turntable.scheme=continuous", "turntable.rate_dps=36.0"),
    ("turntable.scheme=continuous", "turntable.rate_dps=360.0"),
    ("turntable.scheme=reversing", "turntable.rate_dps=36.0"),
    ("turntable.scheme=indexing", "turntable.positions=8", "turntable.rate_dps=36.0"),
])
def test_ideal_straight_and_turn_ten_minutes(over):
    sim = simulate(scenario(600.0, "shared.trajectory=straight_and_turn",
                            "shared.earth_rotation=true", *over))
    out = navigate(sim, rins="nav.mode=cins" not in over)
    att, pos, _ = max_errors(errors(sim, out, every=10))
    assert att < 1e-6
    assert pos < 0.01


def test_table_aiding_is_what_makes_fast_rotation_accurate():
    """Textbook coning/sculling on raw sensor increments at 1.8 deg per sample drifts."""
    sim = simulate(scenario(60.0, "turntable.rate_dps=360.0"))
    aided = max_errors(errors(sim, navigate(sim, rins=True), every=10))
    plain = max_errors(errors(sim, navigate(sim, rins=True, table_aided=False), every=10))
    assert aided[2] < 1e-10 and plain[2] > 1e-3  # velocity [m/s] after one minute
    assert aided[0] < 1e-12 and plain[0] > 1e-9  # attitude [rad]


def test_earth_model_switch_removes_earth_rate_from_navigation():
    sim = simulate(scenario(60.0, "shared.earth_rotation=true", "turntable.scheme=none",
                            "nav.mode=cins"))
    out = navigate(sim, rins=False, earth_model=EarthModel(rotation=False))
    att = errors(sim, out).attitude_rad
    # The navigation frame does not turn with the Earth, so the sensed Earth rate appears as
    # an attitude drift omega_ie_n t (up to the small transport rate of the velocity error).
    lat = sim.truth.lat_rad[0]
    t = sim.k * sim.dt_s
    np.testing.assert_allclose(att[:, 0], WGS84_OMEGA_IE_RPS * np.cos(lat) * t, rtol=5e-3)
    np.testing.assert_allclose(att[:, 2], -WGS84_OMEGA_IE_RPS * np.sin(lat) * t, rtol=5e-3)


# ---------------------------------------------------------------------------------------------
# chunk invariance


def noisy_two_axis(duration_s: float):
    return simulate(scenario(
        duration_s, "shared.trajectory=straight_and_turn", "shared.turn_rate_dps=30.0",
        "shared.straight_s=1.0", "turntable.scheme=two_axis", "turntable.rate_dps=200.0",
        "turntable.inner_rate_dps=90.0", "imu.gyro_bias_dph=[30.0, -20.0, 10.0]",
        "imu.accel_bias_mps2=[0.02, 0.01, -0.03]", "imu.gyro_arw_dpsh=0.5",
        "imu.accel_vrw_mpsph=0.1", "imu.gyro_misalignment_ppm=[300.0, 0.0, 0.0, 0.0, 0.0, 0.0]"))


def assert_states_equal(a: NavStates, b: NavStates) -> None:
    for f in ("t_s", "C_ns", "C_nb", "v_n", "lat_rad", "lon_rad", "h_m"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)


@pytest.mark.parametrize("rins", [True, False])
def test_chunk_invariance_bit_for_bit(rins):
    sim = noisy_two_axis(6.0)
    n = sim.n
    whole = navigate(sim, rins=rins)
    one_by_one = navigate(sim, rins=rins, chunks=list(range(n + 1)))
    rng = np.random.default_rng(3)
    cuts = np.unique(np.concatenate([[0, n], rng.integers(1, n, 40)])).tolist()
    ragged = navigate(sim, rins=rins, chunks=cuts)
    assert_states_equal(whole, one_by_one)
    assert_states_equal(whole, ragged)


def test_table_memo_reuses_only_the_same_table():
    """A TableMemo entry is read back only for the same stamps, encoder readings and state
    before the batch (then every bit is the same); anything else is computed again."""
    sim = noisy_two_axis(2.0)
    n = sim.n
    whole = navigate(sim, rins=True)
    memo = TableMemo()
    for _ in range(2):  # stored, then read back
        assert_states_equal(whole, navigate(sim, rins=True, table_memo=memo))
    assert (memo.hits, memo.kept_samples) == (1, n)
    cuts = [0, n // 3, n]  # other batches: other keys, computed and kept
    assert_states_equal(whole, navigate(sim, rins=True, chunks=cuts, table_memo=memo))
    assert memo.hits == 1
    moved = sim.encoder_imu.angles_rad.copy()  # one angle one ulp off: not the same table
    moved[n // 2, 0] = np.nextafter(moved[n // 2, 0], np.inf)
    mem2 = TableMemo()
    navigate(sim, rins=True, table_memo=mem2)
    other = navigate(sim, rins=True, table_memo=mem2, angles=moved)
    assert mem2.hits == 0
    assert_states_equal(other, navigate(sim, rins=True, angles=moved))
    full = TableMemo(max_samples=n - 1)  # no room: computed, not kept
    assert_states_equal(whole, navigate(sim, rins=True, table_memo=full))
    assert full.kept_samples == 0


def test_table_memo_interpolates_changed_readings_again():
    te = np.arange(10) * 0.1
    a = (0.3 * te)[:, None]
    r = np.full((10, 1), 0.3)
    ti = te[1:] - 0.05
    memo = TableMemo()
    first = memo.interpolate(te, a, r, ti)
    again = memo.interpolate(te.copy(), a.copy(), r.copy(), ti.copy())
    assert again[0] is first[0]  # the kept result
    b = a.copy()
    b[4, 0] += 1e-3
    moved = memo.interpolate(te, b, r, ti)
    ref = interpolate_encoder(te, b, r, ti, unwrap=False)
    np.testing.assert_array_equal(moved[0], ref[0])
    assert not np.array_equal(moved[0], first[0])


def test_rows_return_the_same_solution_at_those_samples():
    """``rows`` only chooses which samples' solutions are written: the same bits there, the
    same state after the batch; rows out of order or out of range are refused."""
    sim = noisy_two_axis(2.0)
    n = sim.n
    t = sim.k * sim.dt_s
    enc = sim.encoder_imu
    full = make_navigator(sim, rins=True)
    some = make_navigator(sim, rins=True)
    args = (t, sim.omega_is_s, sim.f_s, enc.angles_rad[1:], enc.rates_rps[1:])
    ref = full.update_rates(*args)
    rows = np.array([0, 7, n // 2, n - 1])
    got = some.update_rates(*args, rows=rows)
    for f in ("t_s", "C_ns", "C_nb", "v_n", "lat_rad", "lon_rad", "h_m"):
        np.testing.assert_array_equal(getattr(got, f), getattr(ref, f)[rows], err_msg=f)
    np.testing.assert_array_equal(some.snapshot()[0], full.snapshot()[0])
    assert len(some.update_rates(t[:0] + t[-1] + 1.0, sim.omega_is_s[:0], sim.f_s[:0],
                                 enc.angles_rad[:0], enc.rates_rps[:0], rows=[])) == 0
    for bad in ([3, 3], [2, 1], [-1], [n]):
        nav = make_navigator(sim, rins=True)
        with pytest.raises(ValueError, match="rows must increase"):
            nav.update_rates(*args, rows=bad)


def test_increments_and_mean_rates_agree_and_snapshot_restores():
    sim = noisy_two_axis(2.0)
    t = sim.k * sim.dt_s
    h = np.diff(np.concatenate([[0.0], t]))[:, None]
    enc = sim.encoder_imu
    a = make_navigator(sim, rins=True)
    b = make_navigator(sim, rins=True)
    ra = a.update_rates(t, sim.omega_is_s, sim.f_s, enc.angles_rad[1:], enc.rates_rps[1:])
    rb = b.update(t, sim.omega_is_s * h, sim.f_s * h, enc.angles_rad[1:], enc.rates_rps[1:])
    np.testing.assert_allclose(ra.C_nb, rb.C_nb, atol=1e-14)
    np.testing.assert_allclose(ra.v_n, rb.v_n, atol=1e-12)
    c = make_navigator(sim, rins=True)
    half = sim.n // 2
    c.update_rates(t[:half], sim.omega_is_s[:half], sim.f_s[:half], enc.angles_rad[1:half + 1],
                   enc.rates_rps[1:half + 1])
    snap = c.snapshot()
    first = c.update_rates(t[half:], sim.omega_is_s[half:], sim.f_s[half:],
                           enc.angles_rad[half + 1:], enc.rates_rps[half + 1:])
    c.restore(snap)
    again = c.update_rates(t[half:], sim.omega_is_s[half:], sim.f_s[half:],
                           enc.angles_rad[half + 1:], enc.rates_rps[half + 1:])
    assert_states_equal(first, again)
    assert c.count == sim.n
    np.testing.assert_array_equal(c.C_ns, again.C_ns[-1])
    np.testing.assert_allclose(c.C_nb, again.C_nb[-1], atol=1e-15)


# ---------------------------------------------------------------------------------------------
# encoder


def test_c_bs_from_encoder_matches_turntable():
    rng = np.random.default_rng(0)
    ang = rng.uniform(-10, 10, (50, 2))
    np.testing.assert_allclose(c_bs_from_encoder(("z", "x"), ang),
                               dcm_from_angles(("z", "x"), ang), atol=1e-15)
    np.testing.assert_allclose(c_bs_from_encoder(["y"], ang[0, :1]),
                               frames.rot_y(ang[0, 0]), atol=1e-15)


def test_encoder_interpolation_unwraps_and_is_exact_for_constant_rate():
    rate = 2.0 * np.pi  # one revolution per second
    t_enc = np.arange(0, 501) * 0.01
    true = (0.3 + rate * t_enc)[:, None]
    wrapped = (true + np.pi) % (2 * np.pi) - np.pi
    rates = np.full_like(true, rate)
    np.testing.assert_allclose(unwrap_encoder(t_enc, wrapped, rates),
                               wrapped[0] + (true - true[0]), atol=1e-12)
    t_imu = np.arange(1, 1001) * 0.005
    ang, rat = interpolate_encoder(t_enc, wrapped, rates, t_imu)
    np.testing.assert_allclose(ang[:, 0], wrapped[0, 0] + rate * t_imu, atol=1e-11)
    np.testing.assert_allclose(rat, rate)
    # Without rates, steps below pi are still unwrapped correctly.
    ang2, none = interpolate_encoder(t_enc, wrapped, None, t_imu)
    assert none is None
    np.testing.assert_allclose(ang2, ang, atol=1e-11)


def test_wrapped_encoder_angles_navigate_the_same():
    sim = simulate(scenario(30.0, "turntable.rate_dps=360.0", "imu.gyro_bias_dph=[1.0,2.0,3.0]"))
    enc = sim.encoder_imu
    wrapped = (enc.angles_rad + np.pi) % (2 * np.pi) - np.pi
    t = sim.k * sim.dt_s
    a = make_navigator(sim, rins=True).update_rates(
        t, sim.omega_is_s, sim.f_s, enc.angles_rad[1:], enc.rates_rps[1:])
    tr = sim.truth
    b = Navigator(0.0, tr.C_nb[0], tr.v_n[0], tr.lat_rad[0], tr.lon_rad[0], tr.h_m[0],
                  axes=enc.axes, angles0_rad=wrapped[0], rates0_rps=enc.rates_rps[0])
    rb = b.update_rates(t, sim.omega_is_s, sim.f_s, wrapped[1:], enc.rates_rps[1:])
    np.testing.assert_allclose(a.C_nb, rb.C_nb, atol=1e-12)
    np.testing.assert_allclose(a.v_n, rb.v_n, atol=1e-10)


def test_quantized_encoder_barely_reaches_the_integrated_solution():
    """Encoder quantization about the table axis moves rotation between the body increment
    and T^BS, so C_ns, velocity and position hardly notice; C_nb shows the quantization."""
    q_deg = 0.01
    base = ("turntable.rate_dps=36.0",)
    ideal = simulate(scenario(60.0, *base))
    quant = simulate(scenario(60.0, *base, f"turntable.encoder_resolution_deg={q_deg!r}"))
    e = errors(quant, navigate(quant, rins=True))
    e0 = errors(ideal, navigate(ideal, rins=True))
    assert np.abs(e.attitude_rad).max() < np.deg2rad(q_deg)  # within one step
    assert np.abs(e.position_m).max() < 1e-4
    assert np.abs(e0.position_m).max() < 1e-8


def test_encoder_rate_steps_are_located_exactly():
    """Indexing and reversing change the table rate inside a sample interval; the navigator
    locates the step from the two end rates, so the ideal solution stays exact."""
    for over in (("turntable.scheme=indexing", "turntable.rate_dps=90.0",
                  "turntable.dwell_s=0.0123"),
                 ("turntable.scheme=reversing", "turntable.rate_dps=360.0",
                  "turntable.reverse_every_revs=0.37",
                  "turntable.encoder_rate_hz=1000.0")):  # the encoder rule at 360 deg/s
        sim = simulate(scenario(60.0, "shared.earth_rotation=true", *over))
        att, pos, vel = max_errors(errors(sim, navigate(sim, rins=True)))
        assert att < 1e-11 and vel < 1e-9, over


# ---------------------------------------------------------------------------------------------
# API checks


def test_update_refuses_bad_input():
    sim = simulate(scenario(0.05, "turntable.rate_dps=36.0"))
    nav = make_navigator(sim, rins=True)
    t = sim.k * sim.dt_s
    with pytest.raises(ValueError, match="encoder angles"):
        nav.update_rates(t, sim.omega_is_s, sim.f_s)
    with pytest.raises(ValueError, match="rates"):
        nav.update_rates(t, sim.omega_is_s, sim.f_s, sim.encoder_imu.angles_rad[1:])
    with pytest.raises(ValueError, match="increase"):
        nav.update_rates(t[::-1], sim.omega_is_s, sim.f_s, sim.encoder_imu.angles_rad[1:],
                         sim.encoder_imu.rates_rps[1:])
    with pytest.raises(ValueError, match="angles0_rad"):
        Navigator(0.0, np.eye(3), np.zeros(3), 0.5, 0.5, 0.0, axes=("x",))
    with pytest.raises(ValueError, match="unknown table axis"):
        Navigator(0.0, np.eye(3), np.zeros(3), 0.5, 0.5, 0.0, axes=("q",), angles0_rad=[0.0])
    assert nav.count == 0


def test_empty_update_and_small_batches():
    sim = simulate(scenario(0.1))
    nav = make_navigator(sim, rins=True)
    empty = nav.update_rates(np.empty(0), np.empty((0, 3)), np.empty((0, 3)),
                             np.empty((0, 1)), np.empty((0, 1)))
    assert len(empty) == 0 and nav.count == 0
    t = sim.k * sim.dt_s
    enc = sim.encoder_imu
    for k in range(sim.n):
        s = nav.update_rates(t[k:k + 1], sim.omega_is_s[k:k + 1], sim.f_s[k:k + 1],
                             enc.angles_rad[k + 1:k + 2], enc.rates_rps[k + 1:k + 2])
        assert len(s) == 1
    assert nav.count == sim.n and nav.t_s == t[-1]


def test_instantaneous_samples_are_demodulated_at_their_stamps():
    """imu.output = rate: sample values at the stamps. Rectangular increments would lag the
    turning sensor frame by half an interval; the navigator's instantaneous mode does not."""
    sim = simulate(scenario(60.0, "imu.output=rate", "turntable.rate_dps=36.0",
                            "shared.earth_rotation=true"))
    assert sim.kind == "rate"
    good = max_errors(errors(sim, navigate(sim, rins=True, samples="instantaneous")))
    lagged = max_errors(errors(sim, navigate(sim, rins=True)))
    assert good[0] < 1e-11 and good[1] < 1e-6
    assert lagged[1] > 1.0  # metres after a minute
    with pytest.raises(ValueError, match="samples"):
        make_navigator(sim, rins=True, samples="sometimes")
