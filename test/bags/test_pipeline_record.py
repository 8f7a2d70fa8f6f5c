"""``rins run --record``: the real pipeline recorded, counted, and re-navigated from the bag."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from rins_msgs.msg import EncoderReading, NavError
from rins_nav.bag import info, reader
from rins_nav.bag.renav import renavigate_bag
from rins_nav.core.offline import output_indices
from rins_sim.ros import convert as rc
from rins_sim.world.scenario import load_scenario
from rins_testing import REPO_ROOT
from rins_testing.std_outputs import assert_std_outputs_equal_nav_state

DURATION = 2.0


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 2 s run of the default scenario (CINS and RINS stacks), recorded."""
    import subprocess
    import sys

    from rins_testing import child_env

    tmp = tmp_path_factory.mktemp("pipeline")
    bag = tmp / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "rins_nav.cli", "run", "--duration", str(DURATION), "--rate",
         "2.0", "--quiet", "--record", str(bag), "--log-dir", str(tmp / "log")],
        capture_output=True, text=True, env=child_env(), cwd=REPO_ROOT, timeout=240)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return bag, proc.stdout + proc.stderr


def test_recorded_run_has_every_published_message(recorded):
    path, _ = recorded
    sc = load_scenario(REPO_ROOT / "config" / "default.yaml",
                       [f"shared.duration_s={DURATION}"])
    n = sc.n_imu_samples
    n_enc = int(DURATION * sc.turntable.encoder_rate_hz) + 1
    rows = len(np.union1d(output_indices(sc), [n]))
    expected = {}
    for ns in ("/cins", "/rins"):
        expected |= {f"{ns}/imu/data": n, f"{ns}/encoder": n_enc, f"{ns}/truth": n + 1,
                     f"{ns}/nav/state": rows, f"{ns}/nav/error": rows,
                     f"{ns}/nav/odometry": rows, f"{ns}/nav/fix": rows,
                     f"{ns}/joint_states": n_enc}
    with reader.open_bag(path) as bag:
        counts = {t: i.count for t, i in bag.topics.items()}
        assert {t: counts.get(t) for t in expected} == expected
        assert set(counts) - set(expected) <= {"/diagnostics", "/clock"}
        for topic in expected:  # every message decodes as its type, in stamp order
            times, datas = bag.raw(topic)
            assert times.tolist() == sorted(times.tolist())
            for d in datas[:3] + datas[-3:]:
                bag.deserialize(topic, d)
        # Each stack's scenario as its nodes ran it: the CINS stack has no turning table.
        assert sorted(reader.choose_stacks(bag, None)) == ["/cins", "/rins"]
        cins, rins = bag.scenario(namespace="/cins"), bag.scenario(namespace="/rins")
        assert (cins.turntable.scheme, cins.nav.mode) == ("none", "cins")
        assert (rins.turntable.scheme, rins.nav.mode) == ("continuous", "rins")


def test_recorded_odometry_and_fix_rebuilt_to_ned_equal_the_nav_state(recorded):
    path, _ = recorded
    with reader.open_bag(path) as bag:
        for ns in ("/cins", "/rins"):
            assert_std_outputs_equal_nav_state(bag, ns)
        # the table's joint states are the encoder's readings, stamp for stamp
        enc = [deserialize_message(d, EncoderReading) for d in bag.raw("/rins/encoder")[1]]
        joints = [deserialize_message(d, JointState) for d in bag.raw("/rins/joint_states")[1]]
        assert [rc.from_time(m.header.stamp) for m in joints] == [
            rc.from_time(m.header.stamp) for m in enc]
        assert [list(m.position) for m in joints] == [[a.angle for a in m.axes] for m in enc]
        assert list(joints[0].name) == ["table_outer_joint"]
        # rins bag info lists them with their types, every definition stored
        shown = {t["name"]: t for t in info.describe(bag)["topics"]}
        for topic, typ in (("/rins/nav/odometry", "nav_msgs/msg/Odometry"),
                           ("/rins/nav/fix", "sensor_msgs/msg/NavSatFix"),
                           ("/rins/joint_states", "sensor_msgs/msg/JointState")):
            assert shown[topic]["type"] == typ and shown[topic]["definition_stored"]
            assert shown[topic]["known"] and shown[topic]["count"] > 10


def test_offline_replay_equals_the_live_run(recorded, tmp_path):
    path, _ = recorded
    got = renavigate_bag(path, tmp_path / "re", quiet=True)
    with reader.open_bag(path) as bag:
        for ns, result in got.items():
            _, datas = bag.raw(f"{ns}/nav/error")
            live = [deserialize_message(d, NavError) for d in datas]
            assert [m.imu_samples for m in live] == result.k.tolist() + (
                [] if result.k[-1] == result.n_imu else [result.n_imu])
            for name, attr in (("attitude_error_ned", "attitude_rad"),
                               ("velocity_error_ned", "velocity_mps"),
                               ("position_error_ned", "position_m")):
                rec = np.array([[getattr(m, name).x, getattr(m, name).y, getattr(m, name).z]
                                for m in live])
                assert np.array_equal(rec[:len(result.k)], getattr(result.errors, attr)), ns
                assert np.array_equal(rec[-1], getattr(result.final, attr)[-1]), ns


def test_every_message_decodes_with_rosbags_anyreader_and_with_rclpy(recorded):
    """Users read bags with rosbags: every message of every topic of a recorded bag decodes
    with ``rosbags.highlevel.AnyReader`` (the bag's own schemas) and with rclpy, and the two
    agree on the joint states (effort NaN per joint, as ros2_control fills an absent one)."""
    import importlib
    import math

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path, _ = recorded
    counts: dict[str, int] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for conn, _t, raw in r.messages():
            by_rosbags = r.deserialize(raw, conn.msgtype)
            pkg, _, name = conn.msgtype.split("/")
            cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
            by_rclpy = deserialize_message(raw, cls)
            if conn.msgtype == "sensor_msgs/msg/JointState":
                assert list(by_rosbags.position) == list(by_rclpy.position)
                assert list(by_rosbags.velocity) == list(by_rclpy.velocity)
                assert len(by_rclpy.effort) == len(by_rclpy.name) >= 1
                assert all(math.isnan(e) for e in [*by_rosbags.effort, *by_rclpy.effort])
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    with reader.open_bag(path) as bag:
        assert counts == {t: i.count for t, i in bag.topics.items()}
    assert counts["/rins/joint_states"] > 0


def test_bag_info_gives_the_runs_duration_not_the_side_topics(recorded):
    """/clock and /diagnostics go on while the pipeline stops (a 10 s run showed as 151 s):
    the duration is the data's; what goes on after it is named with the bag's whole span."""
    path, _ = recorded
    with reader.open_bag(path) as bag:
        d = info.describe(bag)
    assert d["duration_s"] == pytest.approx(DURATION, abs=0.05), d["duration_s"]
    assert d["bag_span_s"] >= d["duration_s"]
    text = info.format_text(d)
    if d["bag_span_s"] > d["duration_s"] + 0.01:
        assert set(d["after_the_data"]) <= {"/clock", "/diagnostics"} and d["after_the_data"]
        assert "recorded after the data's end" in text


def test_recorded_run_draws_errors_png_beside_the_bag(recorded):
    """rins run --record DIR: errors.png of the rows it received goes beside the bag (named
    in its final lines), its CSVs into the log folder; the bag's nav/error holds those rows."""
    path, out = recorded
    png = path / "errors.png"
    assert f"wrote {png} in " in out and png.stat().st_size > 20_000
    log = path.parent / "log"
    with reader.open_bag(path) as bag:
        for ns in ("cins", "rins"):
            got = np.loadtxt(log / f"errors_{ns}.csv", delimiter=",", skiprows=1)
            times, _ = bag.raw(f"/{ns}/nav/error")
            assert got.shape == (len(times), 10)
