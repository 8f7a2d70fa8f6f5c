"""The navigation node: stamp matching, bad messages, holes; same result as ``rins sim``.

The test is the IMU, the encoder and the truth: it publishes the offline simulation's
samples as messages (out of order, with bad ones in between) to a navigation node in this
process, whose ``imu`` and ``turntable`` parameters come from two parameter-host nodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu

from rins_msgs.msg import EncoderReading, NavError, NavState
from rins_nav.core.offline import run_offline
from rins_nav.nodes.nav_node import REJECT_KINDS, NavNode
from rins_sim.ros import convert as rc
from rins_sim.ros.node import data_qos, output_qos
from rins_sim.world.grid import SampleGrid
from rins_sim.world.scenario import load_scenario
from rins_sim.world.simulate import simulate
from rins_testing import spin_until
from rins_testing.live import PAPER, Background, cli, param_host

CASE = PAPER / "gyro_bias_rins.yaml"
DURATION = 2.0


class Feeder:
    """Publishes the simulation of a scenario as IMU, encoder and truth messages."""

    def __init__(self, node, scenario):
        self.sc = scenario
        self.sim = simulate(scenario)
        epoch = scenario.world.epoch_s
        self.g = SampleGrid(epoch, scenario.imu.rate_hz)
        self.ge = SampleGrid(epoch, scenario.turntable.encoder_rate_hz)
        qos = data_qos()
        self.imu = node.create_publisher(Imu, "imu/data", qos)
        self.enc = node.create_publisher(EncoderReading, "encoder", qos)
        self.truth = node.create_publisher(NavState, "truth", qos)
        enc = self.sim.encoder
        self.units = enc.axis_units
        self.resolution = enc.resolution_rad

    def imu_msg(self, k, frame="imu_link", stamp_ns=None, w=None):
        i = k - 1
        msg = rc.new_imu_msg(frame, [0.0] * 9, [0.0] * 9)
        return rc.fill_imu(msg, self.g.stamp_ns(k) if stamp_ns is None else stamp_ns,
                           self.sim.omega_is_s[i] if w is None else w, self.sim.f_s[i])

    def enc_msg(self, j, units=None, angle=None):
        msg = rc.new_encoder_msg("base_link", "imu_link",
                                 self.units if units is None else units, self.resolution)
        a = self.sim.encoder.angles_rad[min(j, self.sim.encoder.t_s.shape[0] - 1)]
        return rc.fill_encoder(msg, self.ge.stamp_ns(j), a if angle is None else angle,
                               self.sim.encoder.rates_rps[min(j, len(self.sim.encoder.t_s) - 1)])

    def send_imu(self, ks):
        for k in ks:
            self.imu.publish(self.imu_msg(k))

    def send_enc(self, js):
        for j in js:
            self.enc.publish(self.enc_msg(j))

    def send_truth(self, ks):
        tr = self.sim.truth
        vals = rc.nav_state_values([self.g.stamp_ns(k) for k in ks], NavState.MODE_TRUTH,
                                   tr.C_nb[ks], tr.v_n[ks], tr.lat_rad[ks], tr.lon_rad[ks],
                                   tr.h_m[ks], list(ks))
        codec = rc.nav_state_codec()
        for v in vals:
            self.truth.publish(codec.encode(v))


@pytest.fixture
def stack(ros_context, ros_node, destroy_later, request):
    """(nav node, feeder, executor, errors received, scenario) for the paper case."""
    nav_params = getattr(request, "param", {})
    args = cli(CASE, duration_s=DURATION)
    hosts = [param_host(ros_context, "imu", "imu", args),
             param_host(ros_context, "turntable", "turntable", args)]
    destroy_later.extend(hosts)
    with Background(ros_context, *hosts):
        nav = NavNode(context=ros_context, cli_args=args, parameter_overrides=[
            Parameter(k, value=v) for k, v in nav_params.items()])
    destroy_later.append(nav)
    scenario = load_scenario(CASE, [f"shared.duration_s={DURATION!r}"])
    feeder = Feeder(ros_node, scenario)
    errors: dict[int, NavError] = {}
    ros_node.create_subscription(NavError, "nav/error",
                                 lambda m: errors.__setitem__(m.imu_samples, m), data_qos())
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(nav)
    ex.add_node(ros_node)
    spin_until(ex, lambda: all(p.get_subscription_count() == 1 for p in
                               (feeder.imu, feeder.enc, feeder.truth)), 20.0,
               what="nav subscriptions matched")
    yield nav, feeder, ex, errors, scenario
    ex.shutdown()


def _unchanged(nav, snap, k_done):
    state, count = nav.navigator.snapshot()
    return np.array_equal(state, snap[0]) and count == snap[1] and nav.k_done == k_done


def test_bad_messages_are_counted_and_never_integrated(stack):
    nav, feeder, ex, errors, scenario = stack
    n = scenario.n_imu_samples
    n_enc = len(feeder.sim.encoder.t_s)
    feeder.send_truth(list(range(n + 1)))
    # good data out of order: matched by stamp, not by arrival
    feeder.send_enc([1, 0, 3, 2, 5, 4, 7, 6, 9, 8, 11, 10])
    feeder.send_imu([2, 1, 4, 3, 6, 5, 8, 7, 10, 9])
    spin_until(ex, lambda: nav.k_done == 10, 20.0, what=lambda: f"k_done {nav.k_done}")
    assert nav.state == "running"

    g = feeder.g
    bad = {
        "non_finite": lambda: feeder.imu.publish(feeder.imu_msg(11, w=[math.nan, 0.0, 0.0])),
        "wrong_frame_id": lambda: feeder.imu.publish(feeder.imu_msg(11, frame="base_link")),
        "off_grid": lambda: feeder.imu.publish(feeder.imu_msg(11, stamp_ns=g.stamp_ns(11) + 1000)),
        "out_of_range": lambda: feeder.imu.publish(feeder.imu_msg(1, stamp_ns=g.stamp_ns(n + 5))),
        "duplicate_stamp": lambda: feeder.send_imu([10]),
        "time_backwards": lambda: feeder.send_imu([3]),
        "wrong_axes": lambda: feeder.enc.publish(feeder.enc_msg(12, units=[[0.0, 1.0, 0.0]])),
        "encoder_gap": lambda: feeder.send_enc([12 + 100]),
    }
    assert set(bad) == set(REJECT_KINDS)
    for kind, send in bad.items():
        snap = nav.navigator.snapshot()
        send()
        spin_until(ex, lambda kind=kind: nav.rejects.counts[kind] == 1, 10.0, what=kind)
        assert _unchanged(nav, snap, 10), kind
    # a non-finite encoder reading and a duplicate truth: counted under their kinds
    feeder.enc.publish(feeder.enc_msg(12, angle=[math.inf]))
    feeder.send_truth([5])
    spin_until(ex, lambda: nav.rejects.counts["non_finite"] == 2
               and nav.rejects.counts["duplicate_stamp"] == 2, 10.0)

    # a hole: samples 12.. arrive before 11, which is late (within max_wait_s): waited for
    feeder.send_enc(range(12, 30))
    feeder.send_imu(range(12, 20))
    for _ in range(5):
        ex.spin_once(timeout_sec=0.02)
    assert nav.k_done == 10
    feeder.send_imu([11])
    spin_until(ex, lambda: nav.k_done == 19, 10.0)

    feeder.send_enc(range(30, n_enc))
    feeder.send_imu(range(20, n + 1))
    spin_until(ex, lambda: nav.state == "done" and n in errors, 30.0,
               what=lambda: f"k_done {nav.k_done}, state {nav.state}")
    assert nav.gave_up == {"imu_missing": 0, "encoder_missing": 0}
    assert nav.integrated == n
    # the node's solution is the offline one, to the last digit
    off = run_offline(scenario)
    got = {k: rc.nav_error_from_msg(m) for k, m in errors.items()}
    assert sorted(got) == sorted({*off.k.tolist(), n})
    for i, k in enumerate(off.k.tolist()):
        _, a, v, p = got[k]
        assert a.tolist() == off.errors.attitude_rad[i].tolist()
        assert v.tolist() == off.errors.velocity_mps[i].tolist()
        assert p.tolist() == off.errors.position_m[i].tolist()


@pytest.mark.parametrize("stack", [{"max_wait_s": 0.2}], indirect=True)
def test_a_missing_sample_is_given_up_after_max_wait(stack):
    nav, feeder, ex, errors, scenario = stack
    feeder.send_truth([0])
    feeder.send_enc(range(0, 20))
    feeder.send_imu([1, 2, 3, 4, 5, 7, 8, 9])
    spin_until(ex, lambda: nav.k_done == 5, 10.0)
    spin_until(ex, lambda: nav.k_done == 9, 5.0, what=lambda: f"k_done {nav.k_done}")
    assert nav.gave_up["imu_missing"] == 1 and nav.integrated == 8
    feeder.send_imu([6])  # too late now: refused, the solution goes on
    spin_until(ex, lambda: nav.rejects.counts["time_backwards"] == 1, 5.0)
    assert nav.k_done == 9


@pytest.mark.parametrize("stack", [{"output_history": 3}], indirect=True)
def test_late_subscribers_get_the_last_output_history_rows(stack, ros_node):
    """nav.output_history bounds what each output keeps for late subscribers (and with it
    the node's memory): one that joins after the run gets the last 3 rows, in order."""
    nav, feeder, ex, errors, scenario = stack
    n, n_enc = scenario.n_imu_samples, len(feeder.sim.encoder.t_s)
    assert nav.pub_state.qos_profile.depth == nav.pub_error.qos_profile.depth == 3
    assert all(p.qos_profile.depth == 3 for p in nav.std_outputs.publishers)
    feeder.send_truth(range(n + 1))
    feeder.send_enc(range(n_enc))
    feeder.send_imu(range(1, n + 1))
    spin_until(ex, lambda: nav.state == "done" and n in errors, 30.0,
               what=lambda: f"k_done {nav.k_done}, state {nav.state}")
    late: list[NavError] = []
    ros_node.create_subscription(NavError, "nav/error", late.append, output_qos())
    spin_until(ex, lambda: len(late) >= 3, 20.0, what=lambda: f"{len(late)} late rows")
    rows = sorted(errors)
    assert [m.imu_samples for m in late[:3]] == rows[-3:]
