"""Bags that rins did not write, navigated offline with the hardware parameters.

Every bag here is written inside the test by a plain rosbags script
(:mod:`rins_testing.foreign_bag`): ``sensor_msgs/Imu`` in a driver's REP 103 axes with its
frame id and the sensor-data QoS ``ros2 bag record`` stores, a ros2_control JointState table,
stamps with jitter and drops (:func:`rins_testing.hil_peer.streams`), two IMU topics, no IMU
topic, sqlite3 storage. ``rins replay BAG --offline --params HW --out DIR`` must navigate them
with the one streaming navigator, give the files the issue names, refuse what it cannot
navigate in one line, and equal a bag of the same samples in rins's own axes bit for bit.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rins_nav import cli
from rins_nav.bag import recording
from rins_nav.core.nav_errors import nav_errors
from rins_sim.world.scenario import load_scenario
from rins_testing import foreign_bag as fb
from rins_testing.hil_peer import streams

EPOCH, LAT, LON = fb.EPOCH, fb.LAT, fb.LON
hw_file = fb.hardware_params


def errors_vs_truth(sol, s):
    """The errors of solution.csv rows against the world's truth at their stamps."""
    from rins_sim.world import frames

    t_rel = sol[:, 0] + (s.imu_ns[0] * 1e-9 - EPOCH)
    tr = s.world.truth(t_rel)
    C = frames.euler_to_dcm(*np.radians(sol[:, 7:10]).T)
    return nav_errors(t_rel, tr.C_nb, tr.v_n, tr.lat_rad, tr.lon_rad, tr.h_m, C, sol[:, 4:7],
                      np.radians(sol[:, 1]), np.radians(sol[:, 2]), sol[:, 3])


def replay(capsys, *args):
    """``rins replay ... --offline`` in this process: (status, stderr lines)."""
    status = cli.main(["replay", *map(str, args), "--offline"])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return status, err


def read_solution(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    return lines[0], np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])


def imu_topic(s, axes="flu", name="/imu/data", frame_id="imu_link"):
    store = fb.typestore_with_rins_msgs()
    return fb.Topic(name, "sensor_msgs/msg/Imu",
                    fb.imu_messages(store, s.imu_ns, s.omega_is_s, s.f_s, axes=axes,
                                    frame_id=frame_id))


@pytest.fixture
def cins(tmp_path):
    path = hw_file(tmp_path)
    return path, streams(load_scenario(path))


def test_a_driver_bag_in_flu_axes_navigates_as_the_same_samples_in_frd(tmp_path, capsys, cins):
    hw, s = cins
    fb.write_bag(tmp_path / "flu", [imu_topic(s, "flu")])
    fb.write_bag(tmp_path / "frd", [imu_topic(s, "frd")])
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--set", "nav.imu_axes=flu",
                     "--out", tmp_path / "o_flu")
    assert st == 0, err
    assert not any("warning" in e for e in err), err
    st, err = replay(capsys, tmp_path / "frd", "--params", hw, "--out", tmp_path / "o_frd")
    assert st == 0, err
    # the same samples in the driver's axes and in S: the same solution, to the last bit
    a = (tmp_path / "o_flu" / "solution.csv").read_text()
    assert a == (tmp_path / "o_frd" / "solution.csv").read_text()
    header, sol = read_solution(tmp_path / "o_flu" / "solution.csv")
    assert header == "t_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,yaw_deg"
    assert sorted(p.name for p in (tmp_path / "o_flu").iterdir()) == [
        "solution.csv", "solution.png", "summary.json"]  # solution.png: its picture
    # rows at t0 + j / 10 Hz (the first sample at or after each), t_s since the first stamp
    assert sol[0, 0] == 0.0 and np.all(np.diff(sol[:, 0]) > 0.05)
    span = (s.imu_ns[-1] - s.imu_ns[0]) * 1e-9
    assert 0.0 <= span - sol[-1, 0] < 0.1 + 0.011
    # against the truth at the row stamps: ideal sensors, so only the integration of
    # jittered instantaneous samples (trapezoid) errs
    e = errors_vs_truth(sol, s)
    assert np.max(np.linalg.norm(e.position_m[:, :2], axis=1)) < 0.5
    # the turn's rate steps (0 -> 15 deg/s -> 0) fall inside sample intervals, where the
    # trapezoid of instantaneous samples errs by up to rate * h / 2 at each
    assert np.max(np.abs(e.attitude_rad[:, :2])) < 1e-6
    assert np.max(np.abs(e.attitude_rad[:, 2])) < 2 * math.radians(15.0) * 0.0105 / 2
    summary = json.loads((tmp_path / "o_flu" / "summary.json").read_text())
    assert summary["time_base"] == "stamps" and summary["mode"] == "cins"
    assert summary["source"]["imu_topic"] == "/imu/data"
    assert summary["final"]["t_s"] == span  # the last sample, a row or not
    assert summary["span_s"] == span
    # the drops of the driver are counted as missing samples, nothing rejected
    n_nominal = round(20.0 * 100.0) + 1
    assert abs(summary["samples"]["missing"]["imu"] - (n_nominal - s.imu_ns.shape[0])) <= 3
    assert summary["samples"]["rejected"] == {}
    assert summary["samples"]["integrated"] == s.imu_ns.shape[0] - 1


def test_flu_read_as_frd_is_named_at_once_and_frd_stays_quiet(tmp_path, capsys, cins):
    hw, s = cins
    fb.write_bag(tmp_path / "flu", [imu_topic(s, "flu")])
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--out", tmp_path / "o")
    assert st == 0
    warn = [e for e in err if "warning" in e]
    assert len(warn) == 1 and "nav.imu_axes" in warn[0] and "flu" in warn[0].lower(), err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["warnings"] and "nav.imu_axes" in summary["warnings"][0]
    # what the warning is about: gravity read upside down, kilometres in 20 s
    _, sol = read_solution(tmp_path / "o" / "solution.csv")
    assert abs(sol[-1, 3]) > 1000.0
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--set", "nav.imu_axes=flu",
                     "--out", tmp_path / "o2")
    assert st == 0 and not [e for e in err if "warning" in e], err
    assert json.loads((tmp_path / "o2" / "summary.json").read_text())["warnings"] == []


def test_samples_in_g_are_named_too(tmp_path, capsys, cins):
    hw, s = cins
    store = fb.typestore()
    msgs = fb.imu_messages(store, s.imu_ns, s.omega_is_s, s.f_s / 9.80665, axes="frd")
    fb.write_bag(tmp_path / "g", [fb.Topic("/imu/data", "sensor_msgs/msg/Imu", msgs)])
    st, err = replay(capsys, tmp_path / "g", "--params", hw, "--out", tmp_path / "o")
    warn = [e for e in err if "warning" in e]
    assert st == 0 and len(warn) == 1 and "norm" in warn[0] and "nav.imu_axes" in warn[0]


def test_sqlite3_storage_gives_the_mcap_solution(tmp_path, capsys, cins):
    hw, s = cins
    fb.write_bag(tmp_path / "m", [imu_topic(s)])
    fb.write_bag(tmp_path / "q", [imu_topic(s)], storage="sqlite3")
    assert list((tmp_path / "q").glob("*.db3"))
    for name in ("m", "q"):
        st, err = replay(capsys, tmp_path / name, "--params", hw, "--set", "nav.imu_axes=flu",
                         "--out", tmp_path / f"o_{name}")
        assert st == 0, err
    assert (tmp_path / "o_m" / "solution.csv").read_text() == \
        (tmp_path / "o_q" / "solution.csv").read_text()
    assert json.loads((tmp_path / "o_q" / "summary.json").read_text())["source"]["storage"] \
        == "sqlite3"


def test_two_imu_topics_one_chosen_the_other_named(tmp_path, capsys, cins):
    hw, s = cins
    fb.write_bag(tmp_path / "two", [imu_topic(s, name="/imu/data"),
                                    imu_topic(s, name="/imu2/data")])
    st, err = replay(capsys, tmp_path / "two", "--params", hw, "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1, err
    assert "/imu/data" in err[0] and "/imu2/data" in err[0] and "--imu-topic" in err[0]
    assert not (tmp_path / "o" / "solution.csv").exists()
    st, err = replay(capsys, tmp_path / "two", "--params", hw, "--set", "nav.imu_axes=flu",
                     "--imu-topic", "/imu2/data", "--out", tmp_path / "o")
    assert st == 0, err
    assert any("/imu/data" in e and "not" in e for e in err), err
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["source"]["imu_topic"] == "/imu2/data"


def test_a_bag_without_an_imu_topic_is_one_line(tmp_path, capsys, cins):
    hw, s = cins
    store = fb.typestore()
    fixes = fb.navsatfix_messages(store, s.imu_ns[::100], *([np.full(30, 0.6)] * 3))
    fb.write_bag(tmp_path / "none", [fb.Topic("/gnss/fix", "sensor_msgs/msg/NavSatFix", fixes)])
    st, err = replay(capsys, tmp_path / "none", "--params", hw, "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1, err
    assert "no IMU topic" in err[0] and "/gnss/fix" in err[0]
    # no parameters: the bag is not a rins run's; the hardware parameters are named
    st, err = replay(capsys, tmp_path / "none", "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1 and "nav.time_base 'stamps'" in err[0], err


def test_a_foreign_bag_without_the_hardware_parameters_is_refused_in_one_line(tmp_path,
                                                                             capsys, cins):
    hw, s = cins
    fb.write_bag(tmp_path / "flu", [imu_topic(s)])
    st, err = replay(capsys, tmp_path / "flu", "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1 and "--params" in err[0], err
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--set",
                     "nav.initial_state=world", "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1 and "nav.initial_state" in err[0], err
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--set", "nav.mode=rins",
                     "--set", "nav.table_axes=z", "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1 and "JointState" in err[0] or "EncoderReading" in err[0]
    st, err = replay(capsys, tmp_path / "flu", "--params", hw, "--set",
                     "nav.imu_axes=x,y,-z", "--out", tmp_path / "o")
    assert st == 2 and len(err) == 1 and "nav.imu_axes" in err[0] and "mirror" in err[0], err


@pytest.fixture
def table(tmp_path):
    """A RINS world (the table turning about z at 36 deg/s) and its driver streams."""
    path = hw_file(tmp_path, mode="rins", duration=12.0)
    return path, streams(load_scenario(path))


def test_a_ros2_control_joint_state_table_equals_encoder_readings(tmp_path, capsys, table):
    hw, s = table
    store = fb.typestore_with_rins_msgs()
    joints = ("turntable_yaw_joint",)
    imu = imu_topic(s, "flu")
    fb.write_bag(tmp_path / "js", [imu, fb.Topic(
        "/joint_states", "sensor_msgs/msg/JointState",
        fb.joint_state_messages(store, s.enc_ns, s.angles_rad, s.rates_rps, joints))])
    fb.write_bag(tmp_path / "enc", [imu, fb.Topic(
        "/table/encoder", "rins_msgs/msg/EncoderReading",
        fb.encoder_messages(store, s.enc_ns, s.angles_rad, s.rates_rps, s.axis_units))])
    common = ["--params", hw, "--set", "nav.imu_axes=flu"]
    st, err = replay(capsys, tmp_path / "js", *common, "--set",
                     "nav.encoder_source=joint_states", "--set",
                     "nav.table_joint_names=turntable_yaw_joint", "--out", tmp_path / "o_js")
    assert st == 0, err
    st, err = replay(capsys, tmp_path / "enc", *common, "--out", tmp_path / "o_enc")
    assert st == 0, err
    a = (tmp_path / "o_js" / "solution.csv").read_text()
    assert a == (tmp_path / "o_enc" / "solution.csv").read_text()
    summary = json.loads((tmp_path / "o_js" / "summary.json").read_text())
    assert summary["source"]["encoder_topic"] == "/joint_states"
    assert summary["samples"]["encoder"] == s.enc_ns.shape[0]
    # the table turned (7 turns) and the solution stays on the truth
    _, sol = read_solution(tmp_path / "o_js" / "solution.csv")
    e = errors_vs_truth(sol, s)
    assert np.max(np.linalg.norm(e.position_m[:, :2], axis=1)) < 0.5
    # the wrong joint name: one line naming the parameter and the joints the message has
    st, err = replay(capsys, tmp_path / "js", *common, "--set",
                     "nav.encoder_source=joint_states", "--out", tmp_path / "o_bad")
    assert st == 0  # the node's behaviour: every reading rejected, counted, reported
    summary = json.loads((tmp_path / "o_bad" / "summary.json").read_text())
    assert summary["samples"]["rejected"] == {"wrong_axes": s.enc_ns.shape[0]}
    assert summary["samples"]["integrated"] == 0


def test_a_joint_state_table_without_velocities_uses_the_position_steps(tmp_path, capsys,
                                                                       table):
    hw, s = table
    store = fb.typestore()
    fb.write_bag(tmp_path / "js", [imu_topic(s, "flu"), fb.Topic(
        "/joint_states", "sensor_msgs/msg/JointState",
        fb.joint_state_messages(store, s.enc_ns, s.angles_rad, None, ("table_outer_joint",)))])
    st, err = replay(capsys, tmp_path / "js", "--params", hw, "--set", "nav.imu_axes=flu",
                     "--set", "nav.encoder_source=joint_states", "--out", tmp_path / "o")
    assert st == 0, err
    _, sol = read_solution(tmp_path / "o" / "solution.csv")
    e = errors_vs_truth(sol, s)
    assert np.max(np.linalg.norm(e.position_m[:, :2], axis=1)) < 1.0
    assert np.max(np.abs(e.attitude_rad)) < 1e-3


def test_a_reference_gives_errors_at_the_rows_it_covers(tmp_path, capsys, cins):
    hw, s = cins
    store = fb.typestore()
    # the reference at every 5th IMU stamp (a 20 Hz GNSS/INS), the truth there
    t_ref = s.imu_ns[::5]
    tr = s.world.truth((t_ref - s.imu_ns[0]) * 1e-9 + (s.imu_ns[0] * 1e-9 - EPOCH))
    origin = (math.radians(LAT), math.radians(LON), 0.0)
    odom = fb.odometry_messages(store, t_ref, tr.C_nb, tr.v_n, tr.lat_rad, tr.lon_rad, tr.h_m,
                                origin)
    fixes = fb.navsatfix_messages(store, t_ref, tr.lat_rad, tr.lon_rad, tr.h_m)
    fb.write_bag(tmp_path / "ref", [imu_topic(s), fb.Topic("/ins/odom",
                                                           "nav_msgs/msg/Odometry", odom),
                                    fb.Topic("/gnss/fix", "sensor_msgs/msg/NavSatFix", fixes)])
    common = ["--params", hw, "--set", "nav.imu_axes=flu"]
    st, err = replay(capsys, tmp_path / "ref", *common, "--out", tmp_path / "o")
    assert st == 0, err
    assert not (tmp_path / "o" / "errors.csv").exists()  # no reference asked for
    st, err = replay(capsys, tmp_path / "ref", *common, "--reference", "/ins/odom", "--out",
                     tmp_path / "o_odom")
    assert st == 0, err
    lines = (tmp_path / "o_odom" / "errors.csv").read_text().splitlines()
    assert lines[0] == ("t_s,att_err_n_rad,att_err_e_rad,att_err_d_rad,vel_err_n_mps,"
                        "vel_err_e_mps,vel_err_d_mps,pos_err_n_m,pos_err_e_m,pos_err_d_m")
    err_tab = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    _, sol = read_solution(tmp_path / "o_odom" / "solution.csv")
    assert err_tab.shape[0] >= sol.shape[0] - 2  # every row but the end the reference misses
    # the errors equal those against the truth itself at the same stamps (the reference is
    # the truth 20 times a second, interpolated between)
    t_rel = err_tab[:, 0] + (s.imu_ns[0] * 1e-9 - EPOCH)
    tt = s.world.truth(t_rel)
    rows = np.searchsorted(sol[:, 0], err_tab[:, 0])
    assert np.all(sol[rows, 0] == err_tab[:, 0])
    from rins_sim.world import frames

    C = frames.euler_to_dcm(*np.radians(sol[rows, 7:10]).T)
    e = nav_errors(t_rel, tt.C_nb, tt.v_n, tt.lat_rad, tt.lon_rad, tt.h_m, C, sol[rows, 4:7],
                   np.radians(sol[rows, 1]), np.radians(sol[rows, 2]), sol[rows, 3])
    # linear interpolation between reference samples 0.05 s apart: exact on the legs, off by
    # up to (jump in the rate) x interval / 4 where the turn starts or ends between two
    w_turn, h_ref = math.radians(15.0), 5 * 1.05 / 100.0
    np.testing.assert_allclose(err_tab[:, 7:10], e.position_m, atol=2e-3)
    np.testing.assert_allclose(err_tab[:, 4:7], e.velocity_mps, atol=10.0 * w_turn * h_ref / 4)
    np.testing.assert_allclose(err_tab[:, 1:4], e.attitude_rad, atol=w_turn * h_ref / 4)
    summary = json.loads((tmp_path / "o_odom" / "summary.json").read_text())
    assert summary["errors"]["reference"] == "/ins/odom"
    assert summary["errors"]["rows"] == err_tab.shape[0]
    # a NavSatFix reference: position errors only (nan elsewhere, null in the summary)
    st, err = replay(capsys, tmp_path / "ref", *common, "--reference", "/gnss/fix", "--out",
                     tmp_path / "o_fix")
    assert st == 0, err
    lines = (tmp_path / "o_fix" / "errors.csv").read_text().splitlines()
    e_fix = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    assert np.all(np.isnan(e_fix[:, 1:7]))
    np.testing.assert_allclose(e_fix[:, 7:10], err_tab[:, 7:10], atol=1e-6)
    summary = json.loads((tmp_path / "o_fix" / "summary.json").read_text())
    assert summary["errors"]["final"]["attitude_error_rad"] == [None, None, None]


def test_fixes_drive_the_filter_and_its_sigmas_are_columns(tmp_path, capsys, cins):
    extra = """\
    filter: ekf
    filter_noise: parameters
    fix_rate_hz: 1.0
    fix_sigma_m: 1.0
    fix_source: topic
    filter_gyro_bias_sigma_dph: 40.0
    filter_accel_bias_sigma_mps2: 0.04
"""
    hw = hw_file(tmp_path, extra=extra, name="hw_ekf.yaml")
    s = streams(load_scenario(hw), fix_rate_hz=1.0)
    store = fb.typestore()
    fixes = fb.navsatfix_messages(store, s.fix_ns, *s.fix_lat_lon_h.T)
    fb.write_bag(tmp_path / "gnss", [imu_topic(s), fb.Topic("/gnss/fix",
                                                            "sensor_msgs/msg/NavSatFix", fixes)])
    st, err = replay(capsys, tmp_path / "gnss", "--params", hw, "--set", "nav.imu_axes=flu",
                     "--out", tmp_path / "o")
    assert st == 0, err
    header, sol = read_solution(tmp_path / "o" / "solution.csv")
    assert header.split(",") == list(recording.SOLUTION_COLUMNS + recording.SIGMA_COLUMNS)
    assert np.all(sol[:, 10:] >= 0.0)
    assert sol[-1, 10] < sol[0, 10] + 1.0  # the fixes bound the position sigma
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["filter"]["updates"]["fix"] >= 15
    assert summary["source"]["fix_topic"] == "/gnss/fix"
    assert (tmp_path / "o" / "filter.csv").is_file()


def test_offline_equals_the_live_node_fed_the_same_messages(tmp_path, capsys, table,
                                                            ros_context, ros_node):
    """The node on hardware topics, in this process, fed the bag's messages as a driver would
    publish them: its nav/state is the --bag-out's nav/state, byte for byte."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    from sensor_msgs.msg import Imu, JointState

    from rins_msgs.msg import NavState
    from rins_nav.bag.reader import open_bag
    from rins_nav.nodes.nav_node import NavNode
    from rins_sim.ros.node import output_qos
    from rins_testing import spin_until
    from rins_testing.live import overlay

    hw, s = table
    store = fb.typestore()
    joints = ("table_z",)
    fb.write_bag(tmp_path / "js", [imu_topic(s, "flu"), fb.Topic(
        "/joint_states", "sensor_msgs/msg/JointState",
        fb.joint_state_messages(store, s.enc_ns, s.angles_rad, s.rates_rps, joints))])
    nav = {"imu_axes": "flu", "imu_mounting_rpy_deg": [0.5, -0.25, 1.0],
           "encoder_source": "joint_states", "table_joint_names": "table_z"}
    sets = [f"nav.{k}={v!r}" if isinstance(v, str) else f"nav.{k}={v}" for k, v in nav.items()]
    sets = [x.replace("'", "") for x in sets]
    st, err = replay(capsys, tmp_path / "js", "--params", hw, *sum((["--set", x] for x in sets),
                                                                    []),
                     "--out", tmp_path / "o", "--bag-out", tmp_path / "with_solution")
    assert st == 0, err
    # --bag-out: a standard bag, every input topic and message, plus the solution topics
    with AnyReader([tmp_path / "with_solution"],
                   default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        state = [(t, raw) for c, t, raw in r.messages(
            connections=[c for c in r.connections if c.topic == "/nav/state"])]
        odom = next(r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(
            connections=[c for c in r.connections if c.topic == "/nav/odometry"]))
    n_rows = len((tmp_path / "o" / "solution.csv").read_text().splitlines()) - 1
    assert counts == {"/imu/data": s.imu_ns.shape[0], "/joint_states": s.enc_ns.shape[0],
                      "/nav/state": n_rows, "/nav/odometry": n_rows, "/nav/fix": n_rows}
    assert odom.child_frame_id == "base_link"
    with open_bag(tmp_path / "js") as bag:
        recorded = list(bag.messages())

    # the live node: the same parameters (reliable subscriptions for the test's publisher)
    args = overlay(tmp_path, hw, {"nav": {**nav, "input_reliability": "reliable"}})
    node = NavNode(context=ros_context, cli_args=args)
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE)
        pubs = {"/imu/data": ros_node.create_publisher(Imu, "imu/data", qos),
                "/joint_states": ros_node.create_publisher(JointState, "joint_states", qos)}
        got: list[bytes] = []
        ros_node.create_subscription(NavState, "nav/state", got.append, output_qos(),
                                     raw=True)
        ex = SingleThreadedExecutor(context=ros_context)
        ex.add_node(node)
        ex.add_node(ros_node)
        spin_until(ex, lambda: all(p.get_subscription_count() == 1 for p in pubs.values())
                   and node.pub_state.get_subscription_count() == 1, 20.0)
        for i, (topic, _, data) in enumerate(recorded):  # as logged: the driver's order
            pubs[topic].publish(bytes(data))
            if i % 200 == 0:
                ex.spin_once(timeout_sec=0.0)
        c = node.core.counters
        spin_until(ex, lambda: c.received["imu"] == s.imu_ns.shape[0]
                   and c.received["encoder"] == s.enc_ns.shape[0]
                   and c.integrated == s.imu_ns.shape[0] - 1 and len(got) >= n_rows, 60.0,
                   what=lambda: f"{len(got)} of {n_rows} states, {c}")
        ex.shutdown()
    finally:
        node.destroy_node()
    assert node.core.counters.received == {"imu": s.imu_ns.shape[0],
                                           "encoder": s.enc_ns.shape[0], "truth": 0}
    # the same values to the last bit (the bytes differ only in CDR alignment padding, whose
    # content is undefined)
    from rclpy.serialization import deserialize_message

    def values(raw):
        m = deserialize_message(bytes(raw), NavState)
        o, v, r = m.orientation, m.velocity_ned, m.rpy
        return (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id, m.mode,
                o.x, o.y, o.z, o.w, r.x, r.y, r.z, v.x, v.y, v.z, m.latitude, m.longitude,
                m.height, m.imu_samples)

    assert [values(x) for x in got] == [values(raw) for _, raw in state]


@pytest.mark.parametrize("axes", ["frd", "flu"])
def test_the_live_node_warns_on_diagnostics_when_flu_is_read_as_frd(tmp_path, cins, axes,
                                                                   ros_context, ros_node):
    """The node on hardware topics fed a REP 103 driver's first seconds: read as FRD (the
    default), /diagnostics goes to WARN with one line naming nav.imu_axes; read as FLU, it
    stays quiet."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu

    from rins_nav.nodes.nav_node import NavNode
    from rins_sim.ros.node import DIAGNOSTICS_TOPIC
    from rins_testing import spin_until
    from rins_testing.live import overlay

    hw, s = cins
    store = fb.typestore()
    n = 300  # 3 s at 100 Hz
    msgs = fb.imu_messages(store, s.imu_ns[:n], s.omega_is_s[:n], s.f_s[:n], axes="flu")
    raw = [bytes(store.serialize_cdr(m, "sensor_msgs/msg/Imu")) for _, m in msgs]
    args = overlay(tmp_path, hw, {"nav": {"imu_axes": axes, "input_reliability": "reliable"}})
    node = NavNode(context=ros_context, cli_args=args)
    status: list = []
    ros_node.create_subscription(
        DiagnosticArray, DIAGNOSTICS_TOPIC,
        lambda arr: status.extend(x for x in arr.status if x.name == "/nav"), 100)
    try:
        pub = ros_node.create_publisher(Imu, "imu/data", QoSProfile(
            history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE))
        ex = SingleThreadedExecutor(context=ros_context)
        ex.add_node(node)
        ex.add_node(ros_node)
        spin_until(ex, lambda: pub.get_subscription_count() == 1, 20.0)
        for data in raw:
            pub.publish(data)
        spin_until(ex, lambda: node.core.counters.integrated == n - 1
                   and node.core.start_check.done, 30.0,
                   what=lambda: f"{node.core.counters}")
        before = len(status)
        spin_until(ex, lambda: len(status) > before, 10.0, what="a diagnostics message")
        ex.shutdown()
    finally:
        node.destroy_node()
    last = status[-1]
    if axes == "frd":
        assert last.level == b"\x01" and "nav.imu_axes" in last.message, last
        assert "\n" not in node.core.start_check.note
    else:
        assert "nav.imu_axes" not in last.message and node.core.start_check.note == "", last
