"""nav/odometry and nav/fix: standard messages of the NED/FRD state, and back."""

from __future__ import annotations

import math

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import NavSatFix

from rins_nav.nodes.std_outputs import StdMessages, StdOutputs
from rins_sim.ros import std_convert
from rins_sim.ros.node import output_qos
from rins_sim.world.enu import LocalEnu
from rins_sim.world.frames import euler_to_dcm, rot_z
from rins_sim.world.scenario import default_scenario
from rins_testing import spin_until

DEG = math.pi / 180.0


def _states(n, seed=5):
    rng = np.random.default_rng(seed)
    C = euler_to_dcm(rng.uniform(-3, 3, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-3, 3, n))
    v = rng.normal(0.0, 20.0, (n, 3))
    lat = 35.7 * DEG + rng.uniform(-0.02, 0.02, n)
    lon = 51.4 * DEG + rng.uniform(-0.02, 0.02, n)
    h = rng.uniform(-100.0, 3000.0, n)
    return C, v, lat, lon, h


def test_odometry_and_fix_round_trip_through_cdr():
    outs = StdMessages(35.7 * DEG, 51.4 * DEG, 0.0, "odom", "base_link", "gnss")
    C, v, lat, lon, h = _states(200)
    for i in range(200):
        stamp = 10**12 + i * 10**8
        odom, fix = outs.messages(stamp, C[i], v[i], lat[i], lon[i], h[i])
        odom = deserialize_message(serialize_message(odom), Odometry)
        fix = deserialize_message(serialize_message(fix), NavSatFix)
        assert (odom.header.frame_id, odom.child_frame_id, fix.header.frame_id) == (
            "odom", "base_link", "gnss")
        assert list(odom.pose.covariance) == [0.0] * 36
        s, C2, v2, lat2, lon2, h2 = std_convert.ned_from_odometry(odom, outs.local)
        assert s == stamp
        np.testing.assert_allclose(C2, C[i], rtol=0.0, atol=1e-14)
        np.testing.assert_allclose(v2, v[i], rtol=0.0, atol=1e-12)
        assert abs(lat2 - lat[i]) < 1e-14 and abs(lon2 - lon[i]) < 1e-14
        assert abs(h2 - h[i]) < 1e-8
        s, flat, flon, fh = std_convert.navsatfix_values(fix)
        assert s == stamp and fh == h[i]
        assert abs(flat - lat[i]) < 1e-15 and abs(flon - lon[i]) < 1e-15
        assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_UNKNOWN
        assert fix.status.status == fix.status.STATUS_FIX


def test_a_block_of_states_gives_the_messages_of_one_state_at_a_time():
    """The node encodes its rows in blocks; the twist's rate chains across blocks, so any
    split gives the messages of one state per call (with and without covariances; the
    stacked frame products may differ in the last bit)."""
    C, v, lat, lon, h = _states(60, seed=9)
    rng = np.random.default_rng(3)
    A = rng.normal(size=(60, 9, 9))
    P = A @ np.swapaxes(A, 1, 2)
    stamps = [10**12 + i * 10**8 for i in range(60)]
    for cov in (None, P):
        one = StdMessages(0.6, 0.9, 10.0, "odom", "base_link")
        singles = [one.encode([stamps[i]], C[i:i + 1], v[i:i + 1], lat[i:i + 1],
                              lon[i:i + 1], h[i:i + 1], None if cov is None else cov[i:i + 1])
                   for i in range(60)]
        blocks = StdMessages(0.6, 0.9, 10.0, "odom", "base_link")
        got = ([], [])
        for a, b in ((0, 1), (1, 25), (25, 26), (26, 60)):
            od, fx = blocks.encode(stamps[a:b], C[a:b], v[a:b], lat[a:b], lon[a:b], h[a:b],
                                   None if cov is None else cov[a:b])
            got[0].extend(od)
            got[1].extend(fx)
        for codec, k in ((std_convert.odometry_codec("odom", "base_link"), 0),
                         (std_convert.navsatfix_codec("base_link"), 1)):
            want = np.array([codec.decode(x[k][0]) for x in singles], dtype=float)
            have = np.array([codec.decode(x) for x in got[k]], dtype=float)
            np.testing.assert_allclose(have, want, rtol=1e-13, atol=1e-9)  # ECEF m: 1e-9
        kind = deserialize_message(got[1][5], NavSatFix).position_covariance_type
        assert kind == (NavSatFix.COVARIANCE_TYPE_UNKNOWN if cov is None
                        else NavSatFix.COVARIANCE_TYPE_KNOWN)
    assert blocks.encode([], np.zeros((0, 3, 3)), np.zeros((0, 3)), [], [], []) == ([], [])


def test_twist_of_a_constant_turn():
    outs = StdMessages(0.6, 0.9, 0.0, "odom", "base_link")
    first, _ = outs.messages(0, rot_z(0.0), [10.0, 0.0, 0.0], 0.6, 0.9, 0.0)
    assert (first.twist.twist.angular.x, first.twist.twist.angular.y,
            first.twist.twist.angular.z) == (0.0, 0.0, 0.0)
    # 3 deg/s to the right for 0.1 s, heading 0.3 rad, moving along the heading
    odom, _ = outs.messages(10**8, rot_z(3.0 * DEG * 0.1), [10.0 * math.cos(0.3 * DEG),
                                                              10.0 * math.sin(0.3 * DEG), 0.0],
                            0.6, 0.9, 0.0)
    w, lin = odom.twist.twist.angular, odom.twist.twist.linear
    np.testing.assert_allclose([w.x, w.y, w.z], [0.0, 0.0, -3.0 * DEG], atol=1e-12)
    np.testing.assert_allclose([lin.x, lin.y, lin.z], [10.0, 0.0, 0.0], atol=1e-12)


def test_publishers_are_transient_local_nav_outputs(ros_context, ros_node):
    import rclpy

    node = rclpy.create_node("nav", context=ros_context)
    try:
        sc = default_scenario()
        outs = StdOutputs.from_scenario(node, sc)
        assert outs.std.fix_frame_id == sc.world.body_frame_id  # fix_frame_id "" -> body frame
        C, v, lat, lon, h = _states(5)
        outs.publish([0, 10**8], C[:2], v[:2], lat[:2], lon[:2], h[:2])  # two blocks
        outs.publish([i * 10**8 for i in range(2, 5)], C[2:], v[2:], lat[2:], lon[2:], h[2:])
        got = {"odom": [], "fix": []}
        # subscribed after the fact: transient local delivers what was published
        ros_node.create_subscription(Odometry, "nav/odometry", got["odom"].append,
                                     output_qos())
        ros_node.create_subscription(NavSatFix, "nav/fix", got["fix"].append, output_qos())
        spin_until(ros_node, lambda: len(got["odom"]) == 5 and len(got["fix"]) == 5, 20.0,
                   what=lambda: f"{ {k: len(x) for k, x in got.items()} }")
        local = LocalEnu(sc.world.latitude_deg * DEG, sc.world.longitude_deg * DEG,
                         sc.world.height_m)
        for i, m in enumerate(got["odom"]):
            _, C2, v2, *_ = std_convert.ned_from_odometry(m, local)
            np.testing.assert_allclose(C2, C[i], atol=1e-14)
            np.testing.assert_allclose(v2, v[i], atol=1e-12)
        assert [m.header.frame_id for m in got["odom"]] == [sc.nav.odom_frame_id] * 5
    finally:
        node.destroy_node()
