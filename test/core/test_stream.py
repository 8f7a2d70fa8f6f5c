"""The streaming navigator: fed message by message, in any order, it gives ``rins sim``.

``rins sim`` (:func:`run_offline`) pushes blocks in order; the navigation node pushes one
message at a time as they arrive. The matrix below feeds the simulation's own messages one
at a time (in order, shuffled within the wait window, with duplicates and NaN messages mixed
in) and checks every output row against ``rins sim`` bit for bit, over both IMU output
kinds, every rotation scheme, three encoders, noise, Earth rotation and two trajectories.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rins_nav.core.offline import run_offline
from rins_nav.core.stream import REJECT_KINDS, StreamConfig, StreamNavigator
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import World
from rins_testing.fuzz_stream import sim_messages

SCHEMES = {
    "none": ["turntable.scheme=none", "nav.mode=cins"],
    "continuous": ["turntable.scheme=continuous", "turntable.rate_dps=90.0"],
    "reversing": ["turntable.scheme=reversing", "turntable.rate_dps=90.0",
                  "turntable.reverse_every_revs=0.25"],
    "indexing2": ["turntable.scheme=indexing", "turntable.positions=2",
                  "turntable.rate_dps=180.0", "turntable.dwell_s=0.3"],
    "indexing4": ["turntable.scheme=indexing", "turntable.positions=4",
                  "turntable.rate_dps=180.0", "turntable.dwell_s=0.2"],
    "indexing8": ["turntable.scheme=indexing", "turntable.positions=8",
                  "turntable.rate_dps=180.0", "turntable.dwell_s=0.1"],
    "two_axis": ["turntable.scheme=two_axis", "turntable.rate_dps=60.0",
                 "turntable.inner_rate_dps=25.0"],
}
ENCODERS = {
    "ideal": ["turntable.encoder_rate_hz=100.0"],
    "quantized_delayed": ["turntable.encoder_resolution_deg=0.01",
                          "turntable.encoder_latency_s=0.002", "turntable.encoder_rate_hz=100.0"],
    # slower than the IMU (100 Hz), within the table-motion rules of the scenario table
    "slow": ["turntable.encoder_rate_hz=50.0"],
}
OUTPUTS = ("increment", "rate")
FEEDS = ("in_order", "shuffled", "dirty")
NOISE = ["imu.gyro_arw_dpsh=0.3", "imu.accel_vrw_mpsph=0.05",
         "imu.gyro_bias_instability_dph=5.0", "imu.seed=7"]
ERRORS = ["imu.gyro_bias_dph=[10.0, -20.0, 30.0]", "imu.accel_bias_mps2=[0.01, -0.02, 0.03]",
          "imu.gyro_scale_factor_ppm=[300.0, 200.0, -100.0]"]
MOVING = ["shared.trajectory=straight_and_turn", "shared.straight_s=0.5",
          "shared.turn_rate_dps=30.0", "shared.speed_mps=15.0"]


def scenario(output, scheme, encoder, noise, earth, moving):
    over = ["shared.duration_s=1.5", "imu.rate_hz=100.0", "nav.output_rate_hz=20.0",
            f"imu.output={output}", f"shared.earth_rotation={str(earth).lower()}",
            *SCHEMES[scheme], *ENCODERS[encoder], *ERRORS]
    if noise:
        over += NOISE
    if moving:
        over += MOVING
    return load_scenario(None, over)


messages = sim_messages


def shuffle_within(msgs, rng, window=8):
    out = []
    for i in range(0, len(msgs), window):
        block = msgs[i:i + window]
        rng.shuffle(block)
        out.extend(block)
    return out


def dirty(msgs, rng, kinds):
    """Duplicates of earlier messages and NaN copies mixed in (``kinds`` are refused)."""
    out = []
    bad = 0
    for i, m in enumerate(msgs):
        out.append(m)
        if i > 5 and rng.random() < 0.05:
            dup = msgs[int(rng.integers(max(0, i - 5), i + 1))]
            out.append(dup)
            bad += dup[0] in kinds
        if rng.random() < 0.03:
            kind, stamp, payload = m
            nan = tuple(np.full_like(np.asarray(p, dtype=float), np.nan) for p in payload)
            out.append((kind, stamp, nan))
            bad += kind in kinds
    return out, bad


def feed(sc, msgs, world=None):
    core = StreamNavigator(StreamConfig.from_scenario(sc, world))
    rejects = 0
    for kind, stamp, p in msgs:
        if kind == "imu":
            r = core.push_imu(stamp, p[0], p[1])
        elif kind == "enc":
            r = core.push_encoder(stamp, p[0], p[1])
        else:
            r = core.push_truth(stamp, *p)
        rejects += r is not None
        core.poll(0)  # the clock never moves: no hole is given up
    rows = [r for r in core.take_errors()]
    return core, rows, rejects


CASES = list(itertools.product(OUTPUTS, SCHEMES, ENCODERS))


@pytest.mark.parametrize(("output", "scheme", "encoder"), CASES)
def test_message_by_message_equals_rins_sim(output, scheme, encoder):
    i = CASES.index((output, scheme, encoder))
    rng = np.random.default_rng(i)
    # noise, Earth rotation and trajectory rotate through all 8 combinations over the cases
    noise, earth, moving = (bool(i >> b & 1) for b in range(3))
    sc = scenario(output, scheme, encoder, noise, earth, moving)
    ref = run_offline(sc, open_loop=False)
    msgs, sim = messages(sc)
    world = World.from_scenario(sc)
    for how in FEEDS:
        bad = 0
        if how == "shuffled":
            fed = shuffle_within(list(msgs), rng)
        elif how == "dirty":
            kinds = {"imu", "truth"} | ({"enc"} if sc.nav.mode == "rins" else set())
            fed, bad = dirty(shuffle_within(list(msgs), rng), rng, kinds)
        else:
            fed = msgs
        core, blocks, rejects = feed(sc, fed, world)
        assert rejects == bad, how
        assert core.done and core.counters.integrated == sim.n, how
        got = {}
        for b in blocks:
            for j, k in enumerate(b.key.tolist()):
                got[k] = (b.errors.attitude_rad[j], b.errors.velocity_mps[j],
                          b.errors.position_m[j])
        want_k = [*ref.k.tolist(), sim.n]
        assert sorted(got) == sorted(set(want_k)), how
        for j, k in enumerate(ref.k.tolist()):
            a, v, p = got[k]
            assert a.tobytes() == ref.errors.attitude_rad[j].tobytes(), (how, k)
            assert v.tobytes() == ref.errors.velocity_mps[j].tobytes(), (how, k)
            assert p.tobytes() == ref.errors.position_m[j].tobytes(), (how, k)
        a, v, p = got[sim.n]
        assert a.tobytes() == ref.final.attitude_rad[0].tobytes()
        assert p.tobytes() == ref.final.position_m[0].tobytes()


def test_the_matrix_covers_every_setting():
    seen = {tuple(bool(i >> b & 1) for b in range(3)) for i in range(len(CASES))}
    assert len(seen) == 8
    assert set(REJECT_KINDS) >= {"non_finite", "duplicate_stamp", "time_backwards"}


def test_rate_samples_are_not_navigated_as_means():
    """The drift of the last round: rate output navigated as means gives other errors."""
    sc = scenario("rate", "continuous", "ideal", False, False, False)
    cfg = StreamConfig.from_scenario(sc)
    assert cfg.samples == "instantaneous"
    assert StreamConfig.from_scenario(
        scenario("increment", "continuous", "ideal", False, False, False)).samples == "mean"


def test_a_hole_is_given_up_after_max_wait_on_the_callers_clock():
    sc = load_scenario(None, ["shared.duration_s=0.2", "imu.rate_hz=100.0",
                              "nav.max_wait_s=0.5", *SCHEMES["continuous"]])
    msgs, sim = messages(sc)
    core = StreamNavigator(StreamConfig.from_scenario(sc))
    g = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
    missing = g.stamp_ns(5)
    for kind, stamp, p in msgs:
        if kind == "imu" and stamp != missing:
            core.push_imu(stamp, *p)
        elif kind == "enc":
            core.push_encoder(stamp, *p)
        elif kind == "truth":
            core.push_truth(stamp, *p)
    core.poll(1_000_000_000)
    assert core.last_key == 4
    core.poll(1_400_000_000)  # 0.4 s of waiting: still waiting
    assert core.last_key == 4
    core.poll(1_500_000_000)
    assert core.last_key == sim.n and core.counters.gave_up["imu_missing"] == 1
    late = next(p for kind, stamp, p in msgs if kind == "imu" and stamp == missing)
    assert core.push_imu(missing, *late)[0] == "time_backwards"  # too late now


def test_wrapped_encoder_angles_are_unwrapped_causally():
    """Angles published in (-pi, pi] give the continuous run's result (to rounding)."""
    sc = load_scenario(None, ["shared.duration_s=3.0", "imu.rate_hz=100.0",
                              "turntable.rate_dps=400.0", *ERRORS])
    ref = run_offline(sc, open_loop=False)
    msgs, _ = messages(sc)
    wrapped = []
    for kind, stamp, p in msgs:
        if kind == "enc":
            a = np.asarray(p[0])
            p = ((a + math.pi) % (2 * math.pi) - math.pi, p[1])
        wrapped.append((kind, stamp, p))
    core, blocks, rejects = feed(sc, wrapped)
    assert rejects == 0 and core.done
    last = blocks[-1].errors
    np.testing.assert_allclose(last.attitude_rad[-1], ref.final.attitude_rad[0], rtol=1e-6,
                               atol=1e-12)
    np.testing.assert_allclose(last.position_m[-1], ref.final.position_m[0], rtol=1e-6,
                               atol=1e-9)


@pytest.mark.parametrize("imu_hz, out_hz, duration_s", [
    (200.0, 10.0, 3.0), (200.0, 7.0, 3.1), (100.0, 33.0, 1.0), (250.0, 250.0, 0.5),
    (1000.0, 3.0, 2.0)])
def test_row_tests_equal_the_output_indices(imu_hz, out_hz, duration_s):
    """Both row tests of the grid (a block of samples, and one truth sample) pick exactly
    the output indices and the last sample, for rates that do and do not divide."""
    sc = load_scenario("config/default.yaml", [
        f"shared.duration_s={duration_s}", f"imu.rate_hz={imu_hz}",
        f"turntable.encoder_rate_hz={imu_hz}", f"nav.output_rate_hz={out_hz}"])
    cfg = StreamConfig.from_scenario(sc)
    core = StreamNavigator(cfg)
    n = int(cfg.n_imu)
    want = np.union1d(cfg.output_indices(), [n])
    k = np.arange(n + 1, dtype=np.int64)
    blocks = np.concatenate([core._is_row(b) for b in np.array_split(k, 7)])
    assert np.array_equal(np.nonzero(blocks)[0], want)
    assert [i for i in range(n + 1) if core._is_row_index(i)] == want.tolist()


def test_truth_as_a_quaternion_equals_truth_as_a_dcm():
    """The node pushes the truth's quaternion (turned into a DCM only for kept rows): the
    rows with errors equal those of the same truths pushed as DCMs, bit for bit; a non-finite
    quaternion is rejected like a non-finite DCM."""
    from rins_sim.world import frames

    sc = load_scenario("config/default.yaml", ["shared.duration_s=2.0"])
    msgs, _ = sim_messages(sc)
    outs = []
    for as_quat in (False, True):
        core = StreamNavigator(StreamConfig.from_scenario(sc))
        for kind, stamp, p in msgs:
            if kind == "imu":
                core.push_imu(stamp, p[0], p[1])
            elif kind == "enc":
                core.push_encoder(stamp, p[0], p[1])
            else:
                C, *rest = p
                core.push_truth(stamp, frames.quat_to_dcm(frames.dcm_to_quat(C)) if not as_quat
                                else frames.dcm_to_quat(C), *rest)
            core.poll(0)
        outs.append(list(core.take_errors()))
        bad = core.push_truth(msgs[0][1], (math.nan, 0.0, 0.0, 1.0), *msgs[0][2][1:]) \
            if msgs[0][0] == "truth" else None
        assert bad is not None and bad[0] == "non_finite"
    a, b = (np.concatenate([r.errors.attitude_rad for r in o]) for o in outs)
    assert a.shape[0] == 21 and np.array_equal(a, b)
