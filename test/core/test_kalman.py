"""The navigation filter in the streaming core: alignment against theory, self-calibration,
chunk invariance, consistency (NEES) over an ensemble, and the rules of its parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rins_nav.core.kalman import (
    HEADING_LINEAR_RAD,
    HEADING_UNKNOWN_RAD,
    alignment_theory,
    chi2_band,
    nees,
    triad,
)
from rins_nav.core.offline import run_offline
from rins_sim.errors import ConfigError
from rins_sim.world import frames
from rins_sim.world.earth import WGS84_OMEGA_IE_RPS
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import World
from rins_sim.world.turntable import turntable_from_config

DPH = math.pi / 180.0 / 3600.0
CLEAN = [
    "imu.gyro_scale_factor_ppm=[0.0, 0.0, 0.0]", "imu.accel_scale_factor_ppm=[0.0, 0.0, 0.0]",
    "imu.gyro_misalignment_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
    "imu.accel_misalignment_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
    "imu.gyro_bias_instability_dph=0.0", "imu.accel_bias_instability_mps2=0.0",
]
CINS = ["nav.mode=cins", "turntable.scheme=none"]


def scenario(*items: str):
    return load_scenario("config/default.yaml", [*CLEAN, "nav.filter=ekf", *items])


# -- alignment --------------------------------------------------------------------------------


def test_triad_recovers_a_known_attitude():
    lat = math.radians(35.7)
    C_nb = frames.euler_to_dcm(0.02, -0.01, 1.1)
    f_b = C_nb.T @ np.array([0.0, 0.0, -9.8])
    w_b = C_nb.T @ (WGS84_OMEGA_IE_RPS * np.array([math.cos(lat), 0.0, -math.sin(lat)]))
    err = frames.small_angle_error(C_nb, triad(f_b, w_b, lat, WGS84_OMEGA_IE_RPS))
    assert np.max(np.abs(err)) < 1e-12


@pytest.mark.parametrize("method", ["analytic", "inertial"])
@pytest.mark.parametrize("case", [CINS, [], ["turntable.axis=z"]], ids=["cins", "rins_x",
                                                                       "rins_z_carousel"])
def test_coarse_alignment_heading_equals_the_gyrocompass_theory(case, method):
    """Noise-free gyro bias only: the heading error after ``align_s`` is the closed form
    ``-atan2(eps_E, omega_ie cos L + eps_N)`` of the body-averaged bias (carouseling); the
    tilt is exact. Fixed IMU: the whole bias; about x: its x part; about z (vertical): 0.
    The inertial-frame method adds the vertical bias's drift over the window (``5/9 eps_D
    T``), takes its north bias's tilt out, and equals the closed form to first order."""
    bias_dph = np.array([2.0, -1.5, 1.0])
    sc = scenario("shared.duration_s=125.0", "shared.heading_deg=30.0", "nav.align_s=120.0",
                  f"imu.gyro_bias_dph=[{bias_dph[0]}, {bias_dph[1]}, {bias_dph[2]}]",
                  "imu.accel_bias_mps2=[0.0, 0.0, 0.0]", "imu.gyro_arw_dpsh=0.0",
                  "imu.accel_vrw_mpsph=0.0", f"nav.align_method={method}", *case)
    r = run_offline(sc, open_loop=False)
    assert r.filter_final is not None and r.filter_final["aligned_at_s"] == 120.0
    i = int(np.nonzero(r.t_s == 120.0)[0][0])
    err = r.errors.attitude_rad[i]
    world = World.from_scenario(sc)
    t = np.arange(1, 24001) / 200.0
    if sc.nav.mode == "rins":
        cbs = turntable_from_config(sc.turntable).C_bs(t)
    else:
        cbs = np.broadcast_to(np.eye(3), (t.shape[0], 3, 3))
    C_nb = world.truth(np.array([120.0])).C_nb[0]
    lat = math.radians(sc.world.latitude_deg)
    window = 120.0 if method == "inertial" else 0.0
    theory = alignment_theory(C_nb, cbs, bias_dph * DPH, lat, WGS84_OMEGA_IE_RPS,
                              window_s=window)
    gyrocompass = alignment_theory(C_nb, cbs, bias_dph * DPH, lat, WGS84_OMEGA_IE_RPS)
    if method == "analytic":
        assert abs(err[2] - theory) < 1e-5 + 1e-4 * abs(theory)
        assert np.max(np.abs(err[:2])) < 1e-7
    else:
        drift = theory - gyrocompass  # 5/9 eps_D T: the second-order rest is within 0.2 of it
        assert abs(err[2] - theory) < 2e-5 + 2e-3 * abs(theory) + 0.2 * abs(drift)
        # the north bias's tilt (5/8 eps_N T at the end) is estimated from the fit's
        # residual and taken out
        eps_n = C_nb @ np.mean(cbs, axis=0) @ (bias_dph * DPH)
        assert abs(err[0]) < 0.02 * 5.0 / 8.0 * 120.0 * abs(eps_n[0]) + 5e-6
        assert np.max(np.abs(err[:2])) < 3e-5
    if case == ["turntable.axis=z"]:
        assert abs(gyrocompass) < 1e-6
    else:
        assert abs(gyrocompass) > math.radians(1.0)  # the check is not vacuous
    if case == CINS and method == "inertial":
        assert abs(theory - gyrocompass) > 2e-4  # the drift term is tested, not negligible


def _sway(method: str, *items: str):
    """300 s at the pier: the marine sea state at zero speed (roll 5 deg / 10 s, pitch 2 deg /
    7 s, yaw 1.5 deg / 12 s, heave 1 m / 8 s), a coarse alignment over all of it."""
    sc = scenario("shared.duration_s=301.0", "shared.heading_deg=30.0",
                  "shared.trajectory=marine", "shared.speed_mps=0.0",
                  "shared.straight_s=100000.0", "nav.align_s=300.0", "nav.output_rate_hz=1.0",
                  f"nav.align_method={method}", *items)
    r = run_offline(sc, open_loop=False)
    i = int(np.nonzero(r.t_s == 300.0)[0][0])
    return sc, r.errors.attitude_rad[i], np.sqrt(np.diagonal(r.filter_cov[i]))


NAV_GRADE = ["imu.gyro_bias_dph=[0.01, -0.008, 0.012]",
             "imu.accel_bias_mps2=[0.00049, -0.000392, 0.000441]"]


def test_on_a_swaying_base_the_inertial_alignment_holds_and_the_analytic_one_does_not():
    """Noise-free navigation-grade biases, fixed IMU: the sea's rates (whose mean over the
    window is (end - start) / T, 60 deg/h for 5 deg of roll over 300 s against the Earth's
    12 deg/h) throw the mean-rate gyrocompass tens of degrees off; the inertial frame's
    apparent gravity gives the heading the bound of the biases allows."""
    no_noise = ("imu.gyro_arw_dpsh=0.0", "imu.accel_vrw_mpsph=0.0")
    sc, e_in, _ = _sway("inertial", *CINS, *NAV_GRADE, *no_noise)
    _, e_an, _ = _sway("analytic", *CINS, *NAV_GRADE, *no_noise)
    world = World.from_scenario(sc)
    lat = math.radians(sc.world.latitude_deg)
    C_nb = world.truth(np.array([300.0])).C_nb[0]
    bound = alignment_theory(C_nb, np.eye(3)[None], np.array([0.01, -0.008, 0.012]) * DPH, lat,
                             WGS84_OMEGA_IE_RPS,
                             accel_bias_s_mps2=np.array([0.00049, -0.000392, 0.000441]),
                             g_mps2=9.7967, window_s=300.0)
    assert abs(e_in[2] - bound) < 0.05 * abs(bound) + math.radians(0.002), (e_in, bound)
    assert abs(bound) > math.radians(0.005)
    assert abs(e_an[2]) > math.radians(10.0)  # the analytic one fails there
    assert np.max(np.abs(e_in[:2])) < 1e-4


@pytest.mark.parametrize("case", [CINS, ["turntable.axis=z"]], ids=["fixed", "carousel"])
def test_after_the_alignment_the_filter_sigma_covers_the_error_on_a_swaying_base(case):
    """The presets' noise and errors (21 states: the table rate times the scale factors is
    in the model), MEMS and navigation grade: the heading and tilt errors at the end of the
    coarse alignment are within 3 sigma of the covariance the filter starts from."""
    for preset in ("config/presets/adis16465_1.yaml", "config/presets/fog_navigation_grade.yaml"):
        sc = load_scenario(["config/default.yaml", preset],
                           ["nav.filter=ekf", "nav.filter_states=21", "shared.duration_s=121.0",
                            "shared.heading_deg=30.0", "shared.trajectory=marine",
                            "shared.speed_mps=0.0", "shared.straight_s=100000.0",
                            "nav.align_s=120.0", "nav.output_rate_hz=1.0", *case])
        r = run_offline(sc, open_loop=False)
        i = int(np.nonzero(r.t_s == 120.0)[0][0])
        err = r.errors.attitude_rad[i]
        sig = np.sqrt(np.diagonal(r.filter_cov[i]))[:3]
        assert np.all(np.abs(err) < 3.0 * sig), (preset, err, sig)
        P = r.filter_cov[i]
        if sig[2] >= HEADING_LINEAR_RAD:  # no north found (the MEMS fixed): a heading
            assert sig[2] == HEADING_UNKNOWN_RAD and not np.any(P[2, 9:])  # unknown
        elif case == CINS:
            # the heading error and the east gyro bias are tied (the coarse alignment's
            # own error; carouseling averages the bias out): the fine filter must not take
            # the zero residual the alignment left for knowledge of the heading
            p_hb = P[2, 9:12]
            r2 = p_hb @ np.linalg.solve(P[9:12, 9:12], p_hb) / P[2, 2]  # multiple correlation
            assert r2 > 0.05, r2  # (uncorrelated: 0; FOG at 120 s: noise half or more)


# -- self-calibration -----------------------------------------------------------------------


def _selfcal(*case: str):
    sc = scenario("shared.duration_s=600.0", "imu.gyro_bias_dph=[20.0, -15.0, 10.0]",
                  "imu.accel_bias_mps2=[0.015, -0.01, 0.02]", "nav.zupt=always",
                  "nav.zupt_sigma_mps=0.001", "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=1.0",
                  "nav.output_rate_hz=1.0", *case)
    r = run_offline(sc, open_loop=False)
    f = r.filter_final
    p0 = sc.imu
    names = list(f["estimate"])
    est = np.array([f["estimate"][k] for k in names])
    sig = np.array([f["sigma"][k] for k in names])
    true = np.array([f["true_turn_on"][k] for k in names])
    prior = np.abs(np.concatenate([p0.gyro_bias_dph, p0.accel_bias_mps2]))
    return names, est, sig, true, prior


def test_rotation_makes_the_biases_observable_on_a_stationary_base():
    """CINS: the horizontal accelerometer biases stay inseparable from tilt and the vertical
    gyro bias from heading (their sigma stays near the prior); the two-axis RINS estimates
    every bias (sigma a small part of the prior) and each estimate is within 4 sigma."""
    _, est_c, sig_c, true_c, prior = _selfcal(*CINS)
    assert np.all(sig_c[[3, 4]] > 0.5 * prior[[3, 4]])  # ba_x, ba_y
    assert sig_c[2] > 0.5 * prior[2]  # bg_z
    _, est_r, sig_r, true_r, _ = _selfcal("turntable.scheme=two_axis",
                                          "turntable.inner_rate_dps=18.0")
    assert np.all(sig_r[3:] < 0.01 * prior[3:]), sig_r
    assert np.all(sig_r[:3] < 0.1 * prior[:3]), sig_r
    assert np.all(np.abs(est_r - true_r) < 4.0 * sig_r), (est_r, true_r, sig_r)


# -- invariance ---------------------------------------------------------------------------


def test_filter_run_does_not_depend_on_the_chunking():
    sc = scenario("shared.duration_s=30.0", "nav.fix_rate_hz=1.0", "nav.align_s=10.0",
                  "nav.zupt=align", "nav.fine_align_s=10.0")
    a = run_offline(sc, open_loop=False)
    b = run_offline(sc, open_loop=False, chunk=777)
    assert np.array_equal(a.errors.attitude_rad, b.errors.attitude_rad)
    assert np.array_equal(a.errors.position_m, b.errors.position_m)
    assert np.array_equal(a.filter_cov, b.filter_cov)
    assert np.array_equal(a.filter_est, b.filter_est)


def test_without_filter_nothing_changes():
    """``nav.filter: none`` (the default) is the free-inertial run, bit for bit."""
    sc = load_scenario("config/default.yaml", ["shared.duration_s=20.0"])
    r = run_offline(sc, open_loop=False)
    assert r.filter_final is None and r.filter_est is None


# -- consistency --------------------------------------------------------------------------


def test_filter_covariance_matches_the_ensemble_nees():
    """Over N runs (turn-on biases drawn per run, white noise; the model the filter assumes)
    the average NEES of the 15 states lies inside the chi-square 95 % band for >= 90 % of
    the epochs."""
    n_runs = 24
    values = []
    for i in range(n_runs):
        sc = scenario("shared.duration_s=120.0", "imu.rate_hz=100.0",
                      "turntable.encoder_rate_hz=100.0", "nav.output_rate_hz=1.0",
                      "imu.gyro_bias_dph=[0.0, 0.0, 0.0]", "imu.accel_bias_mps2=[0.0, 0.0, 0.0]",
                      "imu.gyro_bias_sigma_dph=[10.0, 10.0, 10.0]",
                      "imu.accel_bias_sigma_mps2=[0.01, 0.01, 0.01]",
                      "nav.filter_attitude_sigma_deg=[0.0001, 0.0001, 0.0001]",
                      "nav.filter_velocity_sigma_mps=0.0001", "nav.filter_position_sigma_m=0.0001",
                      "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=0.5", "imu.seed=7", f"imu.run={i}")
        r = run_offline(sc, open_loop=False)
        truth = r.filter_final["true_turn_on"]
        b_true = np.array([truth[k] for k in truth])
        b_true[:3] *= DPH
        e = np.concatenate([r.errors.attitude_rad, r.errors.velocity_mps, r.errors.position_m,
                            b_true[None] - r.filter_est], axis=1)
        values.append(nees(e[1:], r.filter_cov[1:]))
    mean = np.mean(values, axis=0)
    lo, hi = chi2_band(15 * n_runs)
    inside = np.mean((mean >= lo / n_runs) & (mean <= hi / n_runs))
    assert inside >= 0.9, (inside, mean.min(), mean.max(), lo / n_runs, hi / n_runs)


# -- rules ----------------------------------------------------------------------------------


@pytest.mark.parametrize("items, words", [
    (["nav.fix_rate_hz=1.0"], "nav.filter"),
    (["nav.filter=ekf", "nav.filter_propagation_hz=2.5"], "whole multiple"),
    (["nav.filter=ekf", "nav.fix_rate_hz=0.3"], "nav.filter_rate_hz"),
    (["nav.filter=ekf", "nav.align_s=60.0", "shared.trajectory=marine"], "one place"),
    (["nav.filter=ekf", "nav.zupt=always", "shared.trajectory=marine", "shared.speed_mps=0.0"],
     "stationary"),
    (["nav.filter=ekf", "nav.zupt=align"], "nav.align_s"),
    (["nav.filter=ekf", "nav.vertical_channel=aided"], "aided"),
    (["nav.filter=ekf", "nav.fix_outage_s=[100.0, 50.0]"], "before"),
])
def test_filter_rules_name_the_parameters(items, words):
    with pytest.raises(ConfigError) as exc:
        load_scenario("config/default.yaml", items)
    assert words in str(exc.value)


# -- one filter for every path --------------------------------------------------------------

FEED_CASES = {
    "cins_increment": [*CINS, "imu.output=increment"],
    "rins_two_axis_rate": ["turntable.scheme=two_axis", "turntable.inner_rate_dps=25.0",
                           "turntable.rate_dps=60.0", "imu.output=rate"],
}


@pytest.mark.parametrize("case", list(FEED_CASES))
@pytest.mark.parametrize("fix_source", ["sim", "topic"])
def test_message_by_message_with_the_filter_equals_rins_sim(case, fix_source):
    """The node's path (one message at a time, shuffled within a window; fixes from a
    topic or simulated) gives ``rins sim``'s rows, filter covariance included, bit for bit."""
    from rins_nav.core.stream import StreamConfig, StreamNavigator
    from rins_sim.world.grid import SampleGrid
    from rins_testing.fuzz_stream import sim_messages

    items = ["shared.duration_s=4.0", "imu.rate_hz=100.0", "turntable.encoder_rate_hz=100.0",
             "nav.output_rate_hz=10.0", "nav.fix_rate_hz=1.0", "nav.filter_rate_hz=2.0",
             "nav.align_s=1.0", "nav.zupt=align", "nav.fine_align_s=1.0",
             "imu.gyro_bias_dph=[10.0, -20.0, 30.0]", "imu.seed=3", *FEED_CASES[case]]
    sc_sim = scenario(*items)
    ref = run_offline(sc_sim, open_loop=False)
    sc = scenario(*items, f"nav.fix_source={fix_source}")
    world = World.from_scenario(sc)
    msgs, sim = sim_messages(sc)
    cfg = StreamConfig.from_scenario(sc, world)
    if fix_source == "topic":  # the simulated fixes, published on their epochs
        source = StreamConfig.from_scenario(sc_sim, world).aiding.fix
        g = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
        for e in range(2, 9, 2):
            t = e * 0.5
            msgs.append(("fix", g.stamp_ns(int(round(t * 100))), source(e, t)[0]))
        order = {"fix": 0, "truth": 1, "imu": 2, "enc": 3}
        msgs.sort(key=lambda m: (m[1], order[m[0]]))
    rng = np.random.default_rng(1)
    fed = []
    for i in range(0, len(msgs), 6):  # shuffled within a window (not the fixes' order)
        block = msgs[i:i + 6]
        rng.shuffle(block)
        fed.extend(sorted(block, key=lambda m: m[0] != "fix"))
    core = StreamNavigator(cfg)
    for kind, stamp, p in fed:
        if kind == "imu":
            core.push_imu(stamp, p[0], p[1])
        elif kind == "enc":
            core.push_encoder(stamp, p[0], p[1])
        elif kind == "fix":
            core.push_fix(stamp, *p)
        else:
            core.push_truth(stamp, *p)
        core.poll(0)
    rows = {}
    for b in core.take_errors():
        for j, k in enumerate(b.key.tolist()):
            rows[k] = (b.errors.position_m[j], b.errors.attitude_rad[j], b.filter_cov[j])
    assert core.filter is not None and core.filter.summary.fix == 3  # t = 2, 3, 4 s
    for j, k in enumerate(ref.k.tolist()):
        p, a, c = rows[k]
        assert p.tobytes() == ref.errors.position_m[j].tobytes(), k
        assert a.tobytes() == ref.errors.attitude_rad[j].tobytes(), k
        assert c.tobytes() == ref.filter_cov[j].tobytes(), k


def test_late_fixes_are_used_against_the_solution_at_their_stamps():
    """Fixes from a receiver with 0.3 s of latency arrive after their epoch: each is used at
    the next epoch, compared with the solution at its own stamp. At 10 m/s a fix compared
    with the current solution would be 10 m off; the run stays at the fixes' accuracy.
    Fixes 1.7 s late (after the next fix's epoch, so two are pending at once, as when a
    driver's topics are delivered out of order) are all used too; fixes older than the
    filter's remembered solution are dropped and counted."""
    from rins_nav.core.stream import StreamConfig, StreamNavigator
    from rins_sim.world.grid import SampleGrid
    from rins_testing.fuzz_stream import sim_messages

    items = ["shared.duration_s=10.0", "imu.rate_hz=100.0", "turntable.encoder_rate_hz=100.0",
             "nav.output_rate_hz=1.0", "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=0.5",
             "nav.filter_position_sigma_m=5.0", "shared.trajectory=straight_and_turn",
             "shared.straight_s=100.0", "shared.speed_mps=10.0", "imu.seed=3"]
    sc_sim = scenario(*items)
    world = World.from_scenario(sc_sim)
    source = StreamConfig.from_scenario(sc_sim, world).aiding.fix
    sc = scenario(*items, "nav.fix_source=topic")
    msgs, _ = sim_messages(sc)
    g = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)

    def run(delay_s: float):
        fixes = [("fix", g.stamp_ns(100 * e) + int(delay_s * 1e9), (g.stamp_ns(100 * e),
                  *source(e, float(e))[0])) for e in range(1, 11)]
        order = {"fix": 0, "truth": 1, "imu": 2, "enc": 3}
        core = StreamNavigator(StreamConfig.from_scenario(sc, world))
        for kind, _, p in sorted(msgs + fixes, key=lambda m: (m[1], order[m[0]])):
            if kind == "imu":
                core.push_imu(_, p[0], p[1])
            elif kind == "enc":
                core.push_encoder(_, p[0], p[1])
            elif kind == "fix":
                core.push_fix(*p)
            else:
                core.push_truth(_, *p)
            core.poll(0)
        rows = list(core.take_errors())
        fs = core.filter.summary
        return fs.fix, fs.fix_dropped, rows[-1].errors.position_m[-1]

    n_on, lost_on, pos_on = run(0.0)
    n_late, lost_late, pos_late = run(0.3)
    n_later, lost_later, pos_later = run(1.7)
    assert (n_on, n_late, n_later) == (10, 9, 8)  # the last fixes arrive after the run
    assert lost_on == lost_late == lost_later == 0
    for pos in (pos_on, pos_late, pos_later):
        assert np.linalg.norm(pos) < 1.5, pos
        assert np.linalg.norm(pos - pos_on) < 1.0, (pos, pos_on)
    n_old, lost_old, _ = run(8.0)  # older than the remembered solution (6.4 s)
    assert (n_old, lost_old) == (0, 2), (n_old, lost_old)


# -- more states, outages, body velocity ---------------------------------------------------

def _final(*items: str):
    r = run_offline(scenario(*items), open_loop=False)
    return r, r.filter_final


def test_reversal_separates_the_axis_scale_factor_from_the_axis_bias():
    """21 states, stationary base: turning one way at a constant rate, k_x * rate is a bias
    along x and the two stay inseparable; reversing every revolution separates them."""
    base = ("shared.duration_s=600.0", "imu.rate_hz=100.0", "turntable.encoder_rate_hz=100.0",
            "nav.filter_states=21", "nav.zupt=always", "nav.zupt_sigma_mps=0.001",
            "nav.fix_rate_hz=1.0", "nav.fix_sigma_m=1.0", "nav.output_rate_hz=1.0",
            "imu.gyro_misalignment_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            "imu.accel_misalignment_ppm=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
            "imu.gyro_scale_factor_ppm=[300.0, -200.0, 250.0]")
    _, cont = _final(*base)
    _, rev = _final(*base, "turntable.scheme=reversing")
    assert cont["sigma"]["kg_x_ppm"] > 0.3 * 300.0  # not separated
    assert rev["sigma"]["kg_x_ppm"] < 0.05 * 300.0
    assert abs(rev["estimate"]["kg_x_ppm"] - 300.0) < 4.0 * rev["sigma"]["kg_x_ppm"]
    assert abs(rev["estimate"]["bg_x_dph"] - 20.0) < 4.0 * rev["sigma"]["bg_x_dph"]


def test_fix_outage_shows_the_drift_after_calibration():
    """Fixes stop between 200 s and 300 s: no update in the outage, the position sigma and
    error grow inside it, and the fixes bring both back."""
    r, f = _final("shared.duration_s=400.0", "imu.rate_hz=100.0",
                  "turntable.encoder_rate_hz=100.0", "nav.fix_rate_hz=1.0",
                  "nav.fix_sigma_m=1.0", "nav.output_rate_hz=1.0",
                  "nav.fix_outage_s=[200.0, 300.0]")
    assert f["updates"]["fix"] == 300
    sig = np.sqrt(r.filter_cov[:, 6, 6])
    t = r.t_s
    at = {x: int(np.nonzero(t == x)[0][0]) for x in (199.0, 300.0, 399.0)}
    assert sig[at[300.0]] > 5.0 * sig[at[199.0]]
    assert sig[at[399.0]] < 2.0 * sig[at[199.0]]
    horiz = np.linalg.norm(r.errors.position_m[:, :2], axis=1)
    assert horiz[at[300.0]] > horiz[at[199.0]]


def test_body_velocity_aiding_bounds_the_velocity_error_of_a_ship():
    """A DVL-like body velocity at 1 Hz on the moving ship (no fixes): the velocity error
    stays at its noise level while the free-inertial one grows."""
    ship = ("shared.duration_s=600.0", "imu.rate_hz=100.0", "turntable.encoder_rate_hz=100.0",
            "shared.trajectory=marine", "nav.output_rate_hz=1.0",
            "nav.vertical_channel=fixed")
    free = run_offline(load_scenario("config/default.yaml", [*CLEAN, *ship]), open_loop=False)
    r, f = _final(*ship, "nav.velocity_aiding_rate_hz=1.0", "nav.velocity_aiding_sigma_mps=0.05")
    assert f["updates"]["velocity"] == 600
    v_free = np.linalg.norm(free.final.velocity_mps[0, :2])
    v_kf = np.linalg.norm(r.final.velocity_mps[0, :2])
    assert v_kf < 0.2 < v_free, (v_kf, v_free)


def test_decimated_propagation_changes_the_result_by_a_stated_amount():
    """Covariance steps at 10 Hz (the default) against one step per IMU sample (100 Hz), on
    a two-axis table turning at 36 and 18 deg/s: every sigma within 0.1 %, the estimates
    within 0.01 sigma. At 1 Hz the sigmas are off by a few % (the check can fail)."""
    def run(hz: float):
        r = run_offline(scenario(
            "shared.duration_s=600.0", "imu.rate_hz=100.0", "turntable.encoder_rate_hz=100.0",
            "nav.zupt=always", "nav.zupt_sigma_mps=0.001", "nav.fix_rate_hz=1.0",
            "nav.fix_sigma_m=1.0", "nav.output_rate_hz=1.0", f"nav.filter_propagation_hz={hz}",
            "turntable.scheme=two_axis", "turntable.inner_rate_dps=18.0"), open_loop=False)
        return np.sqrt(np.diagonal(r.filter_cov, axis1=1, axis2=2)), r.filter_est

    s_ref, e_ref = run(100.0)
    s_10, e_10 = run(10.0)
    s_1, _ = run(1.0)
    assert np.max(np.abs(s_10 / s_ref - 1.0)) < 1e-3
    assert np.max(np.abs(e_10 - e_ref) / s_ref[:, 9:15]) < 0.01
    assert np.max(np.abs(s_1 / s_ref - 1.0)) > 1e-2
