"""Stamps on the sample grid and the fixed-layout message codecs (no DDS)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

from rins_msgs.msg import EncoderReading, NavState
from rins_sim.ros import convert as rc
from rins_sim.ros import std_convert as sc
from rins_sim.world import frames
from rins_sim.world.grid import SampleGrid
from rins_sim.world.imu_model import NoiseModel
from rins_sim.world.scenario import default_scenario
from rins_sim.world.simulate import EncoderStream, ImuStream


@pytest.mark.parametrize("epoch_s", [0.0, 1.7e9 + 0.123456789, 12345.5])
@pytest.mark.parametrize("rate_hz", [200.0, 1000.0, 3.0, 0.1, 333.3, 10000.0])
def test_grid_stamps_are_exact_and_invert(epoch_s, rate_hz):
    g = SampleGrid(epoch_s, rate_hz)
    assert g.epoch_ns == round(Fraction(epoch_s) * 10**9)
    for k in [0, 1, 2, 7, 999, 10**6 + 3, 123_456_789]:
        exact = Fraction(k) * 10**9 / Fraction(rate_hz)
        assert abs(g.offset_ns(k) - exact) <= Fraction(1, 2)
        s = g.stamp_ns(k)
        assert g.index(s) == k
        assert g.index(s + 1) is None and g.index(s - 1) is None
        assert g.last_index_at_or_before(s - g.epoch_ns) == k
        assert g.last_index_at_or_before(s - g.epoch_ns - 1) == k - 1
    assert g.index(g.epoch_ns - 1) is None


def test_grid_times_are_the_simulation_floats():
    sc = default_scenario().with_overrides(["shared.epoch_s=1700000000.25",
                                            "shared.duration_s=2.0"])
    imu = ImuStream(sc)
    samples = imu.next(imu.n_total)
    g = SampleGrid(sc.world.epoch_s, sc.imu.rate_hz)
    assert [g.time_s(int(k)) for k in samples.k] == samples.t_s.tolist()
    enc = EncoderStream(sc)
    readings = enc.next(enc.n_total)
    ge = SampleGrid(sc.world.epoch_s, enc.rate_hz)
    assert [ge.time_s(j) for j in range(enc.n_total)] == readings.t_s.tolist()


def test_time_messages():
    t = rc.to_time(1_234_567_890_123_456_789)
    assert (t.sec, t.nanosec) == (1_234_567_890, 123_456_789)
    assert rc.from_time(t) == 1_234_567_890_123_456_789


def test_imu_message_follows_rep145_and_the_noise_model():
    noise = NoiseModel(gyro_arw_rpss=1e-3, accel_vrw_mpsss=2e-3, gyro_gm_sigma_rps=1e-5,
                       gyro_gm_tau_s=100.0)
    cov_w, cov_f = rc.imu_covariances(noise, 0.005)
    assert cov_w[0] == pytest.approx(1e-6 / 0.005 + 1e-10) and cov_w[1] == 0.0
    assert cov_f[4] == pytest.approx(4e-6 / 0.005)
    codec = rc.imu_codec("imu_link", cov_w, cov_f)
    data = codec.encode([12, 345, 0.1, -0.2, 0.3, 1.0, 2.0, -9.8])
    msg = deserialize_message(data, Imu)
    assert msg.header.frame_id == "imu_link"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 345)
    assert msg.orientation_covariance[0] == -1.0
    assert list(msg.angular_velocity_covariance) == cov_w
    assert list(msg.linear_acceleration_covariance) == cov_f
    assert (msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z) == (
        0.1, -0.2, 0.3)
    assert (msg.linear_acceleration.x, msg.linear_acceleration.z) == (1.0, -9.8)


def test_codecs_read_rclpy_serializations_bit_for_bit():
    rng = np.random.default_rng(3)
    codec = rc.imu_codec("imu_link", [0.0] * 9, [0.0] * 9)
    for _ in range(20):
        v = rng.standard_normal(6).tolist()
        msg = rc.fill_imu(rc.new_imu_msg("imu_link", [0.0] * 9, [0.0] * 9), 5 * 10**9 + 7,
                          v[:3], v[3:])
        assert codec.decode(serialize_message(msg)) == [5, 7, *v]
    units = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    enc = rc.encoder_codec("base_link", "imu_link", units, 1e-6)
    msg = rc.fill_encoder(rc.new_encoder_msg("base_link", "imu_link", units, 1e-6), 10**9,
                          [1.5, -2.5], [0.1, 0.2])
    assert enc.decode(serialize_message(msg)) == [1, 0, 1.5, 0.1, -2.5, 0.2]
    back = deserialize_message(enc.encode([1, 0, 1.5, 0.1, -2.5, 0.2]), EncoderReading)
    assert rc.encoder_from_msg(back) == rc.encoder_from_msg(msg)
    # another layout or other constant data: not decoded (deserialized by the node instead)
    msg.child_frame_id = "other"
    assert enc.decode(serialize_message(msg)) is None
    msg.child_frame_id = "imu_link"
    msg.axes[1].axis.y = 1.0
    assert enc.decode(serialize_message(msg)) is None


@pytest.mark.parametrize("make", [
    lambda: rc.imu_codec("imu_link", [0.0] * 9, [0.0] * 9),
    lambda: rc.encoder_codec("base_link", "imu_link", np.array([[0.0, 0.0, 1.0]]), 1e-6),
    rc.nav_state_codec,
    lambda: sc.odometry_codec("odom", "base_link"),
    lambda: sc.navsatfix_codec("gnss"),
    lambda: sc.joint_state_codec(["outer", "inner"]),
], ids=["imu", "encoder", "nav_state", "odometry", "navsatfix", "joint_state"])
def test_codecs_write_zero_padding(make):
    """Every byte of an encoded message outside its data is zero, whatever rclpy left there."""
    from rins_sim.wire import cdr

    codec = make()
    data = codec.encode([1 if c in "iIQB" else 0.25 for c in codec.codes])
    msg = deserialize_message(data, codec.msg_type)
    msgtype, defs = cdr.fielddefs_of_message(msg)
    layout = cdr.layout_of(defs, msgtype, data)
    carried = np.zeros(len(data), dtype=bool)
    for a, b in layout.spans:
        carried[a:b] = True
    assert (~carried).any()  # the layout has padding to check
    padding = np.frombuffer(data, dtype=np.uint8)[~carried]
    assert not padding.any(), padding


def test_nav_state_values_round_trip():
    rng = np.random.default_rng(5)
    C = frames.rotvec_to_dcm(rng.standard_normal((4, 3)))
    v = rng.standard_normal((4, 3))
    vals = rc.nav_state_values([1, 2, 3, 4], NavState.MODE_TRUTH, C, v, [0.6] * 4, [0.9] * 4,
                               [10.0] * 4, [0, 1, 2, 3])
    codec = rc.nav_state_codec()
    for i, row in enumerate(vals):
        msg = deserialize_message(codec.encode(row), NavState)
        stamp, Cm, vm, lat, lon, h = rc.nav_state_from_msg(msg)
        assert stamp == i + 1 and msg.mode == NavState.MODE_TRUTH and msg.imu_samples == i
        np.testing.assert_allclose(Cm, C[i], atol=1e-15)
        assert vm.tolist() == v[i].tolist() and (lat, lon, h) == (0.6, 0.9, 10.0)
        assert codec.decode(serialize_message(msg)) == row
